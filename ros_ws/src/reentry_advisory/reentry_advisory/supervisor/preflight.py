"""Checks of a run before any node starts: the output paths below --out (no links, no input
overwritten), the dispersion summary against the trajectory and the model, the out folder."""

from __future__ import annotations

from pathlib import Path

from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths

RECORDERS = ("mcap_recorder", "rerun_recorder")
RESTARTABLE = ("gms_analyzer", "hq_monitor")


class Preflight:
    """The launcher's checks before start (a mixin: it reads the launcher's options)."""

    def output_files(self) -> list[Path]:
        """Every file a run writes below --out."""
        names = ("gms_analyzer", "hq_monitor", "trajectory_player", *RECORDERS)
        files = [self.summary_path, self.analyzer_summary_path, self.run_summary_path]
        files += [self.out / "logs" / f"{n}.log" for n in names]
        for n in RESTARTABLE:  # later processes: restarts and warm standbys (each may die once)
            n_max = 2 + 2 * self.opts.max_restarts
            files += [self.out / "logs" / f"{n}.{k}.log" for k in range(2, n_max + 1)]
        files += [
            self.out / "logs" / f"{n}_summary.json" for n in (*RECORDERS, "trajectory_player")
        ]
        if self.opts.record:
            bag = self.out / "reentry_advisory"
            files += [bag / f"{bag.name}_0.mcap", bag / "metadata.yaml"]
            files.append(self.out / "reentry_advisory.rrd")
        return files

    def _check_outputs(self) -> None:
        """Before any node starts: no output below --out is reached through a link or is an
        input (the nodes are given resolved paths, so a planted link would be followed there)."""
        inputs = [self.params] + ([Path(self.opts.trajectory)] if self.opts.trajectory else [])
        inputs += [self.opts.dispersion_summary] if self.opts.dispersion_summary else []
        for f in self.output_files():
            safe_paths.refuse_same_file(f, inputs)
            safe_paths.check_output(f, root=self.out)

    def _check_play_window(self, params_doc: dict) -> None:
        """The player's trajectory and play window, checked the way the player checks them
        (load_trajectory, check_play_window) before any node starts: a file the player would
        refuse (negative or absurd times, ...) or a start/end it cannot play is one InputError
        line naming the file and row or the parameter (exit 2)."""
        from reentry_gms.io.trajectory_file import (
            check_play_window,
            load_trajectory,
            resolve_trajectory,
        )

        player = "trajectory_player"
        path = self.opts.trajectory or self._param(params_doc, player, "trajectory_file")
        traj = load_trajectory(resolve_trajectory(path or ""))
        window = []
        for name, given, default in (
            ("start_time", self.opts.start_time, 0.0),
            ("end_time", self.opts.end_time, -1.0),
        ):
            text = self._param(params_doc, player, name) if given is None else given
            try:
                window.append(float(text) if text not in (None, "") else default)
            except ValueError:
                return  # not a number: the player's parameter check names it
        check_play_window(float(traj.t[0]), float(traj.t[-1]), *window)

    def _check_dispersion(self, params_doc: dict) -> list[str]:
        """The analyzer's and monitor's dispersion_summary (--dispersion-summary, else the params
        file's or --node-param's), checked before any node starts: a summary that is malformed,
        of another trajectory or of another model is one InputError line naming the file and the
        key (exit 2). Returns the node parameter for --dispersion-summary ([] without)."""
        from reentry_gms.advisory.dispersion_band import DispersionBand
        from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory

        given = self.opts.dispersion_summary
        files = {}
        for node in ("gms_analyzer", "hq_monitor"):
            value = (
                str(given.resolve())
                if given
                else self._param(params_doc, node, "dispersion_summary")
            )
            if value:
                files[node] = value
        if not files:
            return []
        traj_path = resolve_trajectory(self.opts.trajectory or "")
        traj = load_trajectory(traj_path)
        from reentry_gms.stability.model import DEFAULT_MODEL

        for node, value in files.items():
            model = self._param(params_doc, node, "model") or DEFAULT_MODEL
            band = DispersionBand.for_model(value, model)
            band.check_plan(traj, f"the trajectory {traj_path}")
        return [f"dispersion_summary:={given.resolve()}"] if given else []

    def _param(self, params_doc: dict, node: str, name: str) -> str:
        """A node's parameter as the launch gives it: --node-param, else the params file's
        sections for the node (``/**``, ``/**/node``, ``node``, ``/node``; later wins)."""
        for item in reversed(self.opts.node_params.get(node, [])):
            key, _, value = item.partition(":=")
            if key == name:
                return value
        value = ""
        for section in ("/**", f"/**/{node}", node, f"/{node}"):
            got = (params_doc.get(section) or {}).get("ros__parameters", {}).get(name)
            if got is not None:
                value = str(got)
        return value


class OutDirError(InputError):
    """--out names a file, or a directory that cannot be created."""


def prepare_out(out: Path) -> None:
    """Create ``out`` (and parents) for the recordings; one-line error (exit 2) if it is a file
    or cannot be created. A directory that exists but cannot be written is not refused here: the
    run goes on without recordings and ends failed, saying which file stopped where."""
    if out.exists() and not out.is_dir():
        raise OutDirError(f"--out {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutDirError(f"--out {out}: a parent of it is not a directory") from None
    except NotADirectoryError:
        raise OutDirError(f"--out {out}: a parent of it is not a directory") from None
    except OSError as exc:
        raise OutDirError(f"--out {out}: cannot create it ({exc.strerror or exc})") from None
