"""One launch per ROS domain and namespace on this host: an exclusive ``flock`` on
``$XDG_RUNTIME_DIR/reentry_advisory/domain-<id>[-<namespace>].lock`` (else
``/tmp/reentry_advisory-<uid>/``).

Two suites in one domain and namespace would share every topic (and the clock, which carries no
run id): the second launch refuses with one line (exit 2) instead. Suites in different
namespaces have topics of their own (``/vehicle1/clock``, ...) and may share a domain. The lock
belongs to the open file of the launch process, so the kernel releases it on any exit of that
process, ``kill -9`` included; the file itself stays and only says who held it last (pid, run
id), for the refusal's line.
"""

from __future__ import annotations

import os
from pathlib import Path

from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths


def lock_dir() -> Path:
    runtime = os.environ.get("XDG_RUNTIME_DIR", "")
    if runtime and Path(runtime).is_dir() and os.access(runtime, os.W_OK):
        return Path(runtime) / "reentry_advisory"
    return Path("/tmp") / f"reentry_advisory-{os.getuid()}"


class DomainLock:
    """Held from ``acquire`` until ``release`` (or the end of the process)."""

    def __init__(self, domain_id: int, directory: Path | None = None, namespace: str = "") -> None:
        self.domain_id = int(domain_id)
        self.namespace = namespace.strip("/")
        ns = "-" + self.namespace.replace("/", "+") if self.namespace else ""
        self.path = (directory or lock_dir()) / f"domain-{self.domain_id}{ns}.lock"
        self._lock: safe_paths.FolderLock | None = None

    def acquire(self, run_id: str) -> None:
        """Take the lock (safe_paths.lock_folder); InputError (one line, exit 2) if another
        launch holds it."""
        try:
            self.path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot open the domain lock {self.path}: {exc.strerror}") from exc
        try:
            self._lock = safe_paths.lock_folder(
                self.path.parent,
                "the domain lock folder",
                name=self.path.name,
                note=f"pid {os.getpid()}, run {run_id}",
                probe=False,
            )
        except safe_paths.FolderInUseError as exc:
            where = f" namespace /{self.namespace}" if self.namespace else ""
            raise InputError(
                f"ROS_DOMAIN_ID={self.domain_id}{where} is in use by another reentry-advisory "
                f"launch on this host ({exc.holder}); run this one on another domain "
                "(--domain-id N or ROS_DOMAIN_ID=N) or namespace, or stop the other"
            ) from None

    def release(self) -> None:
        if self._lock is not None:
            self._lock.release()  # closing the file drops the flock
            self._lock = None

    @property
    def held(self) -> bool:
        return self._lock is not None
