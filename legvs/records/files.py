"""Output folders that are never corrupted: atomic files, no write through a link, one
writer and one kind of record per folder.

Three guarantees, one helper each:

* **Atomic files, never through a link.** Every file legvs writes goes to a temporary
  file in the same folder (``.<stem>.tmp<pid>-<random><suffix>``, same suffix so that
  libraries choosing a format by extension still do), created exclusively and without
  following a link (``O_CREAT | O_EXCL | O_NOFOLLOW``: a name planted in advance, link or
  not, is never opened), flushed to disk, then renamed over the final name with
  :func:`os.replace` (and the folder flushed). POSIX makes the rename atomic, and it
  replaces a link at the final name by the file instead of writing where the link points:
  a reader, a crash or a full disk leaves either the previous file or the new one, and no
  file outside the folder is ever touched. :func:`replacing` gives the temporary path (for
  NumPy, OpenCV, FFmpeg), :func:`atomic_open` / :func:`atomic_binary` a handle on the
  exclusively created file, :func:`write_text`, :func:`write_bytes` and :func:`write_json`
  one call; :func:`open_append` opens a table to append to without following a link.
* **One writer per folder.** :class:`FolderLock` holds an exclusive ``flock`` on
  ``<folder>/.legvs.lock`` for as long as a command (or ``Servo.save``) writes there. A
  second writer is refused at once with a one-line :class:`~legvs.errors.InputError` naming
  the folder and the holder's process id. The kernel drops the lock when its process ends,
  however it ends (``kill -9`` included), so a crash never leaves a folder stuck.
* **One kind of record per folder.** A folder holds the record of one kind of command
  (:data:`RECORD_KINDS`: a run, a sweep, a basin map or a comparison, each recognized by
  its marker files); :class:`FolderLock` refuses, once it holds the folder, a folder that
  holds another kind's record, before anything is written.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import json
import math
import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from legvs.core.files import (  # the link-safe primitives, below the stages that write
    _fsync,
    _reason,
    create_temporary,
)
from legvs.core.files import replacing as replacing  # re-exported: the records' API
from legvs.core.files import temporary_path as temporary_path
from legvs.errors import InputError

#: Name of the lock file inside an output folder.
LOCK_NAME = ".legvs.lock"

#: What each kind of record is recognized by: a folder holding one of these files holds
#: that kind's record (``summary.json`` and ``summary.md`` are shared, so they mark none).
RECORD_KINDS: dict[str, tuple[str, ...]] = {
    "run": ("trajectory.npz", "trajectory.csv", "scenario.yaml"),
    "sweep": ("sweep.csv", "sweep.json"),
    "basin": ("basin.csv", "basin.json"),
    "compare": ("comparison.json", "comparison.md"),
}


@contextlib.contextmanager
def atomic_binary(path: str | os.PathLike[str]) -> Iterator[IO[bytes]]:
    """A binary handle on the exclusively created temporary file whose content replaces
    ``path`` atomically when the block ends without error (nothing reopens it by name).

    Raises:
        InputError: the folder cannot be written (full disk, read-only, permissions).
    """
    final = Path(path)
    tmp: Path | None = None
    try:
        tmp, fd = create_temporary(final)
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        _fsync(final.parent)
    except OSError as exc:
        raise InputError(f"{final}: expected a writable file, got {_reason(exc)}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                tmp.unlink()


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], newline: str | None = None) -> Iterator[IO[str]]:
    """A text handle (UTF-8) whose content replaces ``path`` atomically
    (see :func:`atomic_binary`)."""
    with atomic_binary(path) as raw:
        fh = io.TextIOWrapper(raw, "utf-8", newline=newline)
        try:
            yield fh
        finally:
            fh.detach()  # flushed; the binary handle is synced and closed by atomic_binary


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path) as fh:
        fh.write(text)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (an encoded image, for example)."""
    with atomic_binary(path) as fh:
        fh.write(data)


def open_append(path: str | os.PathLike[str]) -> IO[str]:
    """A UTF-8 text handle appending to ``path`` (created if missing), opened without
    following a link and only if it is a regular file.

    Raises:
        OSError: a link (``ELOOP``) or something else than a regular file at ``path``, or
            a folder that cannot be written.
    """
    flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC
    fd = os.open(path, flags | os.O_NONBLOCK, 0o644)
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise OSError(errno.EINVAL, "not a regular file", str(path))
    os.set_blocking(fd, True)
    return os.fdopen(fd, "a", encoding="utf-8", newline="")


def write_json(path: str | os.PathLike[str], data: Any) -> None:
    """Write ``data`` as indented, strict JSON (one trailing newline) to ``path`` atomically.

    A float that is not finite is written ``null`` (JSON has no NaN or infinity)."""
    write_text(path, json.dumps(finite_json(data), indent=2, allow_nan=False) + "\n")


def finite_json(data: Any) -> Any:
    """``data`` with every non-finite float replaced by None (strict JSON)."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: finite_json(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [finite_json(v) for v in data]
    return data


def remove(path: str | os.PathLike[str]) -> None:
    """Remove ``path`` if it exists, durably (the folder flushed)."""
    try:
        os.unlink(path)
    except FileNotFoundError:
        return
    _fsync(Path(path).parent)


#: Characters besides letters and digits that a folder name made from user text keeps.
_PORTABLE = frozenset("._-+=,@")


def folder_name(text: str) -> str:
    """``text`` as a portable folder name: letters, digits and ``._-+=,@`` kept, ``:`` (of
    ``geometric:invariants=pxpy``) written ``+``, anything else (spaces, ``\\``, ``*?<>|"``,
    control characters such as a newline) written ``_``. scp, rsync, Windows and shells
    take it as it is."""
    return "".join(c if c.isalnum() or c in _PORTABLE else "+" if c == ":" else "_" for c in text)


def resumable_folder(parent: Path, text: str) -> Path:
    """``parent / folder_name(text)``, or ``parent / text`` when a folder of that older
    spelling exists and the portable one does not (an earlier sweep or basin map that a
    rerun resumes)."""
    new, old = parent / folder_name(text), parent / text
    if old != new and "/" not in text and old.is_dir() and not new.exists():
        return old
    return new


def make_folder(directory: Path, what: str = "output folder") -> None:
    """Create ``directory`` (and its parents) or say in one line why it cannot be.

    Raises:
        InputError: ``<directory>: expected a writable <what>, got <reason>``.
    """
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise InputError(f"{directory}: expected a writable {what}, got a file") from None
    except OSError as exc:
        raise InputError(f"{directory}: expected a writable {what}, got {_reason(exc)}") from None
    if not directory.is_dir():
        raise InputError(f"{directory}: expected a writable {what}, got a file")


def _read_holder(fd: int) -> str:
    try:
        return os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
    except OSError:
        return "?"


class FolderLock:
    """An exclusive, crash-safe claim on an output folder (a context manager).

    Entering creates the folder if needed and takes a non-blocking ``flock`` on its
    ``.legvs.lock`` file (which then holds the owner's process id, for the message of a
    refused writer); leaving removes the file and releases the lock. The lock belongs to
    the open file, so the kernel releases it when the process exits for any reason (a
    killed process leaves the file, which the next writer reuses). The lock file is opened
    without following a symbolic link and must be a regular file.

    Once held, the folder's record must be of the lock's ``kind`` (:data:`RECORD_KINDS`):
    a folder holding the marker files of another kind is refused (and released).

    Args:
        directory: The folder.
        what: What the folder holds, for messages (``"run folder"``, ``"sweep folder"``).
        kind: The kind of record written there (a key of :data:`RECORD_KINDS`); default:
            the first word of ``what`` when it names one, else none (no kind is checked).

    Raises:
        InputError: the folder cannot be created or written, another process holds it, or
            it holds another kind of record.
    """

    def __init__(
        self, directory: Path, what: str = "output folder", kind: str | None = None
    ) -> None:
        self.directory = Path(directory)
        self.what = what
        first = what.split()[0] if what.split() else ""
        self.kind = kind if kind is not None else (first if first in RECORD_KINDS else None)
        self._fd: int | None = None

    def _check_kind(self) -> None:
        """Refuse a folder that holds the record of another kind than :attr:`kind`."""
        if self.kind is None:
            return
        for kind, names in RECORD_KINDS.items():
            held = [n for n in names if kind != self.kind and os.path.lexists(self.directory / n)]
            if held:
                raise InputError(
                    f"{self.directory}: expected a {self.what} (or a new folder), got the folder "
                    f"of a {kind} record ({held[0]}); use another --out"
                )

    def __enter__(self) -> FolderLock:
        make_folder(self.directory, self.what)
        self._lock()
        try:
            self._check_kind()
        except InputError:
            self._release()
            raise
        return self

    def _lock(self) -> None:
        path = self.directory / LOCK_NAME
        for _ in range(100):  # a lock file removed by its owner between our open and flock
            fd = self._open(path)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                holder = _read_holder(fd)
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise InputError(
                        f"{self.directory}: expected a {self.what} that no other legvs process "
                        f"is writing, got one in use by process {holder}; wait for it or use "
                        "another --out"
                    ) from None
                raise InputError(
                    f"{self.directory}: expected a lockable {self.what}, got {_reason(exc)}"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(path, follow_symlinks=False).st_ino
            except OSError:
                same = False
            if same:
                break
            os.close(fd)  # its owner removed it on a clean exit: take the new one
        else:
            raise InputError(f"{self.directory}: expected a lockable {self.what}, got a race")
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError as exc:  # e.g. a full disk: the folder cannot take the record either
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
            raise InputError(
                f"{self.directory}: expected a writable {self.what}, got {_reason(exc)}"
            ) from None
        self._fd = fd

    def _open(self, path: Path) -> int:
        """Open the lock file itself: never through a symbolic link, never anything but a
        regular file (``O_NOFOLLOW``, then ``fstat``)."""
        flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC | os.O_NONBLOCK
        try:
            fd = os.open(path, flags, 0o644)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise InputError(
                    f"{path}: expected the {self.what}'s lock file, got a symbolic link (remove it)"
                ) from None
            raise InputError(
                f"{self.directory}: expected a writable {self.what}, got {_reason(exc)}"
            ) from None
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise InputError(
                f"{path}: expected the {self.what}'s lock file, got something that is not a "
                "regular file (remove it)"
            )
        return fd

    def __exit__(self, *exc: object) -> None:
        self._release()

    def _release(self) -> None:
        if self._fd is not None:
            # removed while still held: a later writer opens a new file (the inode check of
            # __enter__ catches one that opened this one in between)
            with contextlib.suppress(OSError):
                os.unlink(self.directory / LOCK_NAME)
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None
