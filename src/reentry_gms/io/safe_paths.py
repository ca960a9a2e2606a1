"""Writing output files without following links planted in the output folder.

Every file the suite writes (bags, metadata.yaml, .rrd, summaries, logs, report and analyze
outputs, recovered MCAPs) goes through this module. The rules, for a file ``path`` written below
an output folder ``root`` (the user's ``--out``; default: the file's own folder):

- no folder between ``root`` and the file may be a symbolic link: each is opened with
  ``O_NOFOLLOW | O_DIRECTORY`` relative to its parent's descriptor (``openat``), and missing ones
  are created the same way, so a link planted in ``--out`` is never followed;
- the file itself must not be a symbolic link, nor anything but a regular file, nor a regular
  file with more than one hard link (writing it would change what another name shares);
- the old file is unlinked and the new one created with ``O_CREAT | O_EXCL | O_NOFOLLOW``, so a
  link planted between the check and the open makes the open fail instead of being followed.

``root`` itself may be a link the user chose. A writer this module does not open (Rerun's
``save``) is checked with ``check_output`` just before it opens the file (check before open:
a link planted in that instant is not caught). ``refuse_same_file`` refuses an output that is an
input under another name (equal path, hard link or symbolic link: same st_dev and st_ino).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import os
import stat
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from reentry_gms.errors import InputError

_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC
_NEW_FILE_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
FILE_MODE = 0o644


class UnsafeOutputError(InputError):
    """An output path that would write through a link, or onto an input. str() names it."""


class UnwritableOutputError(UnsafeOutputError, OSError):
    """An output folder or file the system refuses to create (read-only file system, immutable
    or unwritable folder). Also an OSError: a writer that reports a full disk and goes on
    (``except OSError``) treats it the same way; before a run it is one line and exit 2."""


def _relative_parts(path: Path, root: Path) -> tuple[str, ...]:
    try:
        rel = path.relative_to(root)
    except ValueError:
        raise UnsafeOutputError(f"{path}: outside the output folder {root}") from None
    parts = rel.parts
    if not parts or any(p in ("", ".", "..") for p in parts):
        raise UnsafeOutputError(f"{path}: not a file name below the output folder {root}")
    return parts


def _link_error(shown: Path) -> UnsafeOutputError:
    try:
        target = os.readlink(shown)
    except OSError:
        target = "?"
    return UnsafeOutputError(
        f"{shown}: is a symbolic link (to {target}); refusing to write through it"
    )


def _open_dir(parent_fd: int, name: str, shown: Path, create: bool) -> int:
    """The descriptor of folder ``name`` in ``parent_fd``, never following a link."""
    if create:
        try:
            os.mkdir(name, 0o755, dir_fd=parent_fd)
        except FileExistsError:
            pass
        except OSError as exc:  # read-only file system, immutable or unwritable folder, ENOSPC
            raise UnwritableOutputError(f"{shown}: cannot create folder ({exc.strerror})") from None
    try:
        return os.open(name, _DIR_FLAGS, dir_fd=parent_fd)
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.ENOTDIR):
            st = os.stat(name, dir_fd=parent_fd, follow_symlinks=False)
            if stat.S_ISLNK(st.st_mode):
                raise _link_error(shown) from None
            raise UnsafeOutputError(f"{shown}: exists and is not a folder") from None
        raise UnwritableOutputError(f"{shown}: cannot open folder ({exc.strerror})") from None


@contextlib.contextmanager
def _parent_fd(path: Path, root: Path | None, create: bool) -> Iterator[tuple[int, str]]:
    """(descriptor of the file's folder, file name), reached from ``root`` without links."""
    path = Path(os.path.abspath(path))
    root = Path(os.path.abspath(root)) if root is not None else path.parent
    parts = _relative_parts(path, root)
    if create:
        try:
            root.mkdir(parents=True, exist_ok=True)
        except (FileExistsError, NotADirectoryError):
            raise UnsafeOutputError(f"{root}: the output folder or a parent is a file") from None
        except OSError as exc:
            raise UnwritableOutputError(f"{root}: cannot create folder ({exc.strerror})") from None
    try:
        fd = os.open(root, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except NotADirectoryError:
        raise UnsafeOutputError(f"{root}: the output folder is a file") from None
    except FileNotFoundError:
        raise UnsafeOutputError(f"{root}: no such output folder") from None
    except OSError as exc:
        raise UnwritableOutputError(
            f"{root}: cannot open the output folder ({exc.strerror})"
        ) from None
    try:
        shown = root
        for name in parts[:-1]:
            shown = shown / name
            nfd = _open_dir(fd, name, shown, create)
            os.close(fd)
            fd = nfd
        yield fd, parts[-1]
    finally:
        os.close(fd)


def _check_existing(dir_fd: int, name: str, shown: Path) -> bool:
    """True if ``name`` exists (a plain regular file with one link); raise if it is unsafe."""
    try:
        st = os.stat(name, dir_fd=dir_fd, follow_symlinks=False)
    except FileNotFoundError:
        return False
    if stat.S_ISLNK(st.st_mode):
        raise _link_error(shown)
    if not stat.S_ISREG(st.st_mode):
        raise UnsafeOutputError(f"{shown}: exists and is not a regular file")
    if st.st_nlink > 1:
        raise UnsafeOutputError(
            f"{shown}: has {st.st_nlink} hard links; refusing to overwrite a file another name "
            "shares"
        )
    return True


def _create(dir_fd: int, name: str, shown: Path) -> int:
    if _check_existing(dir_fd, name, shown):
        try:
            os.unlink(name, dir_fd=dir_fd)
        except OSError as exc:
            raise UnwritableOutputError(f"{shown}: cannot replace it ({exc.strerror})") from None
    try:
        return os.open(name, _NEW_FILE_FLAGS, FILE_MODE, dir_fd=dir_fd)
    except FileExistsError:
        raise UnsafeOutputError(f"{shown}: appeared while it was being written; refusing") from None
    except OSError as exc:
        raise UnwritableOutputError(f"{shown}: cannot write ({exc.strerror})") from None


def check_output(path: str | Path, *, root: str | Path | None = None) -> Path:
    """Raise UnsafeOutputError unless ``path`` can be written without following a link below
    ``root`` (creating the folders on the way). For writers that open the file themselves."""
    path = Path(path)
    with _parent_fd(path, Path(root) if root is not None else None, create=True) as (fd, name):
        _check_existing(fd, name, path)
    return path


def make_dirs(path: str | Path, *, root: str | Path | None = None) -> Path:
    """``mkdir -p path`` that follows no link below ``root`` (default: path's parent)."""
    path = Path(path)
    with _parent_fd(path / "_", Path(root) if root is not None else path.parent, create=True):
        pass
    return path


def open_output(
    path: str | Path,
    mode: str = "w",
    *,
    root: str | Path | None = None,
    encoding: str | None = "utf-8",
    newline: str | None = None,
) -> IO:
    """A new file at ``path`` opened for writing (``"w"`` text or ``"wb"`` binary), created after
    the checks of the module docstring. Close it (``with``) as any file object."""
    if mode not in ("w", "wb"):
        raise ValueError(f"open_output: mode {mode!r} (only 'w' or 'wb')")
    path = Path(path)
    with _parent_fd(path, Path(root) if root is not None else None, create=True) as (dfd, name):
        fd = _create(dfd, name, path)
    if mode == "wb":
        return os.fdopen(fd, "wb")
    return io.open(fd, "w", encoding=encoding, newline=newline)  # noqa: UP020 (from an fd)


def write_bytes(path: str | Path, data: bytes, *, root: str | Path | None = None) -> Path:
    """Write ``data`` to ``path`` atomically (a new temporary file renamed onto the name), with
    the checks of the module docstring on both names."""
    path = Path(path)
    tmp_name = f".{path.name}.tmp{os.getpid()}"
    with _parent_fd(path, Path(root) if root is not None else None, create=True) as (dfd, name):
        _check_existing(dfd, name, path)
        fd = _create(dfd, tmp_name, path.with_name(tmp_name))
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.replace(tmp_name, name, src_dir_fd=dfd, dst_dir_fd=dfd)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp_name, dir_fd=dfd)
            raise
    return path


def write_text(path: str | Path, text: str, *, root: str | Path | None = None) -> Path:
    """``write_bytes`` of ``text`` in UTF-8."""
    return write_bytes(path, text.encode("utf-8"), root=root)


def refuse_same_file(out: str | Path, inputs: Iterable[str | Path]) -> None:
    """Raise UnsafeOutputError if ``out`` is one of ``inputs`` under any name: the same path, a
    hard link (same st_dev and st_ino) or a symbolic link to it."""
    out = Path(out)
    try:
        st_out = os.stat(out)  # follows a link: a link to an input is that input
    except OSError:
        return
    for src in inputs:
        try:
            st_in = os.stat(src)
        except OSError:
            continue
        if (st_out.st_dev, st_out.st_ino) == (st_in.st_dev, st_in.st_ino):
            raise UnsafeOutputError(f"{out}: is the input {src} (same file); choose another output")


LOCK_NAME = ".reentry_advisory.lock"


class FolderInUseError(UnsafeOutputError):
    """The lock is held by another run. str() names the folder and the holder; ``holder`` is
    what the holder wrote in the lock file (e.g. "pid 1234")."""

    def __init__(self, message: str, holder: str = "") -> None:
        super().__init__(message)
        self.holder = holder


@dataclass
class FolderLock:
    """An exclusive ``flock`` on ``folder/LOCK_NAME``, held while the descriptor is open. The
    kernel releases it when the holder exits, also on ``kill -9``: no stale lock to clean up."""

    folder: Path
    fd: int | None

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


def lock_folder(
    folder: str | Path,
    what: str = "--out",
    name: str = LOCK_NAME,
    note: str = "",
    probe: bool = True,
) -> FolderLock:
    """Take the exclusive lock ``folder/name`` (the folder exists), or raise: a second run on
    the same lock (FolderInUseError, naming the holder), a folder the system refuses to write
    in (UnwritableOutputError: read-only file system, immutable, no permission), a lock file
    that is a link or has other names (UnsafeOutputError). The lock file holds ``note`` (default
    "pid N"); ``probe``: also check that new files can be created in the folder."""
    folder = Path(folder)
    shown = folder / name
    note = note or f"pid {os.getpid()}"
    try:
        dfd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except OSError as exc:
        raise UnwritableOutputError(f"{what} {folder}: cannot open it ({exc.strerror})") from None
    try:
        fd = os.open(name, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC,
                     FILE_MODE, dir_fd=dfd)  # fmt: skip
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise _link_error(shown) from None
        raise UnwritableOutputError(
            f"{what} {folder}: cannot write in it ({exc.strerror})"
        ) from None
    finally:
        os.close(dfd)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink > 1:
            raise UnsafeOutputError(f"{shown}: not a plain file with one name; refusing it")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode("ascii", "replace").strip()[:120] or "?"
            raise FolderInUseError(
                f"{what} {folder}: in use by another run ({holder}); wait for it to "
                "end or choose another folder",
                holder,
            ) from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{note}\n".encode(), 0)
        except OSError as exc:
            raise UnwritableOutputError(
                f"{what} {folder}: cannot write in it ({exc.strerror})"
            ) from None
        if probe:
            _probe_write(folder, what)
    except BaseException:
        os.close(fd)
        raise
    return FolderLock(folder, fd)


def _probe_write(folder: Path, what: str) -> None:
    """UnwritableOutputError unless a new file can be created and removed in ``folder`` (an
    existing lock file opens in an immutable folder; new files do not)."""
    name = f".probe{os.getpid()}"
    try:
        fd = os.open(folder / name, _NEW_FILE_FLAGS, FILE_MODE)
        os.close(fd)
        os.unlink(folder / name)
    except FileExistsError:
        raise UnsafeOutputError(f"{folder / name}: exists (planted?); refusing") from None
    except OSError as exc:
        raise UnwritableOutputError(
            f"{what} {folder}: cannot write in it ({exc.strerror})"
        ) from None
