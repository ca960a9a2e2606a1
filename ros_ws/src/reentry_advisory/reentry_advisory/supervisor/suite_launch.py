"""The suite as launch runs it: the launch file's OpaqueFunction (``suite``), the supervisor's
launch action (``SuperviseSuite``) and ``run_launch``, which runs the launch file through
LaunchService for ``reentry-advisory launch`` (and the bench) exactly as ``ros2 launch`` does."""

from __future__ import annotations

import signal
import sys
import threading
import traceback
from pathlib import Path

from reentry_advisory.supervisor.dds import PACKAGE
from reentry_advisory.supervisor.launcher import Launcher
from reentry_gms.errors import InputError


def _action_base():
    from launch import Action

    return Action


class SuiteFailed(RuntimeError):
    """The run ended with a non-zero exit code (launch's own exit code is then 1)."""


class SuperviseSuite(_action_base()):
    """The launch action that runs ``Launcher.supervise`` in a thread; done (its future) when
    the run has ended, then the launch shuts down. Stop signals to the launch process go to
    ``Launcher.on_signal`` (launch's own handler also sees them and emits Shutdown: its
    processes, each in a session of its own, get no SIGINT from that, only its late SIGTERM)."""

    def __init__(self, launcher: Launcher, **kwargs) -> None:
        super().__init__(**kwargs)
        self.launcher = launcher
        self._future = None

    def execute(self, context):
        loop = context.asyncio_loop
        self._future = loop.create_future()
        self.launcher.attach(context)
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGHUP):
                signal.signal(sig, self.launcher.on_signal)

        def body() -> None:
            try:
                code = self.launcher.supervise()
            except Exception:  # noqa: BLE001 (reported, the launch must still end)
                self.launcher.log(f"launch: supervisor failed:\n{traceback.format_exc()}")
                code = 1
            finally:
                self.launcher.cleanup()
            loop.call_soon_threadsafe(self._finish, context, code)

        threading.Thread(target=body, name="suite-supervisor", daemon=True).start()
        return None

    def _finish(self, context, code: int) -> None:
        from launch.events import Shutdown

        if code and RUNS.get("raise_on_failure", True):
            self._future.set_exception(SuiteFailed(f"the suite ended with exit code {code}"))
        else:
            self._future.set_result(None)
        context.emit_event_sync(Shutdown(reason=f"the suite ended (exit code {code})"))

    def get_asyncio_future(self):
        return self._future


# The Launcher of the last run in this process, for `reentry-advisory launch` (and the bench),
# which run the launch file through LaunchService and then read its exit code and report.
RUNS: dict = {}


def suite(context, *_args, **_kwargs) -> list:
    """The launch file's OpaqueFunction: the run's entities from its launch arguments."""
    from reentry_advisory.supervisor.launch_arguments import ARGUMENTS, options

    args = {name: context.launch_configurations.get(name, d) for name, (d, *_) in ARGUMENTS.items()}
    try:
        opts = options(args)
    except InputError as exc:
        if not RUNS.get("cli"):
            raise
        RUNS["error"] = exc  # a launch argument out of range: one line and exit 2
        return []
    launcher = Launcher(opts, log=RUNS.get("log", print))
    RUNS["launcher"] = launcher
    try:
        return launcher.entities()
    except InputError as exc:
        launcher.domain_lock.release()  # nothing started: the domain is free again
        if not RUNS.get("cli"):
            raise
        launcher.error = exc  # `reentry-advisory launch`: one line and exit 2, nothing started
        return []


def launch_file() -> Path:
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(PACKAGE)) / "launch" / "reentry_advisory.launch.py"


def run_launch(arguments: dict[str, str], log=print) -> tuple[int, Launcher | None]:
    """Run the launch file with these launch arguments through LaunchService (what
    ``ros2 launch`` does); the run's exit code and its Launcher. InputError: nothing started."""
    import logging

    import launch
    from launch.actions import IncludeLaunchDescription
    from launch.launch_description_sources import PythonLaunchDescriptionSource

    RUNS.clear()
    RUNS.update(cli=True, raise_on_failure=False, log=log)
    service = launch.LaunchService(argv=[f"{k}:={v}" for k, v in arguments.items()])
    launch.logging.launch_config.level = logging.WARNING  # the run's own lines on the console
    include = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(launch_file())), launch_arguments=arguments.items()
    )
    service.include_launch_description(launch.LaunchDescription([include]))
    rc = service.run()
    launcher = RUNS.get("launcher")
    if launcher is not None:
        launcher.release_out()
    if RUNS.get("error") is not None:
        raise RUNS["error"]
    if launcher is not None and launcher.error is not None:
        if isinstance(launcher.error, InputError):
            raise launcher.error
        print(str(launcher.error), file=sys.stderr)
        return 2, launcher
    if launcher is None or launcher.code is None:
        return rc or 1, launcher
    return launcher.code, launcher
