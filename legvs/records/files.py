"""Output folders that are never corrupted: atomic files and a single writer.

Two guarantees, one helper each:

* **Atomic files.** Every file legvs writes goes to a temporary file in the same folder
  (``.<stem>.tmp<pid>-<n><suffix>``, same suffix so that libraries choosing a format by
  extension still do), is flushed to disk, then renamed over the final name with
  :func:`os.replace` (and the folder flushed), which POSIX makes atomic: a reader, a
  crash or a full disk leaves either the previous file or the new one, never a torn one.
  :func:`replacing` gives the temporary path (for NumPy, Matplotlib, OpenCV),
  :func:`atomic_open` a text handle and :func:`write_text` / :func:`write_json` one call.
* **One writer per folder.** :class:`FolderLock` holds an exclusive ``flock`` on
  ``<folder>/.legvs.lock`` for as long as a run or a sweep writes there. A second writer is
  refused at once with a one-line :class:`~legvs.errors.InputError` naming the folder and
  the holder's process id. The kernel drops the lock when its process ends, however it
  ends (``kill -9`` included), so a crash never leaves a folder stuck.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import itertools
import json
import math
import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from legvs.errors import InputError

#: Name of the lock file inside an output folder.
LOCK_NAME = ".legvs.lock"

_counter = itertools.count()


def temporary_path(path: Path) -> Path:
    """A fresh temporary name beside ``path``, with its suffix (for :func:`os.replace`)."""
    return path.with_name(f".{path.stem}.tmp{os.getpid()}-{next(_counter)}{path.suffix}")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def replacing(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path that replaces ``path`` atomically when the block ends without error.

    Write the whole file to the yielded path; on success it is synced to disk and renamed
    to ``path`` (:func:`os.replace`); on any exception (``KeyboardInterrupt`` included) it
    is removed and ``path`` is left as it was.

    Raises:
        InputError: the folder cannot be written (full disk, read-only, permissions).
    """
    final = Path(path)
    tmp = temporary_path(final)
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, final)
        _fsync(final.parent)  # the rename itself survives a power cut
    except OSError as exc:
        raise InputError(f"{final}: expected a writable file, got {_reason(exc)}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], newline: str | None = None) -> Iterator[IO[str]]:
    """A text handle (UTF-8) whose content replaces ``path`` atomically (see :func:`replacing`)."""
    with replacing(path) as tmp, tmp.open("w", encoding="utf-8", newline=newline) as fh:
        yield fh


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path) as fh:
        fh.write(text)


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


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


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

    Args:
        directory: The folder.
        what: What the folder holds, for messages (``"run folder"``, ``"sweep folder"``).

    Raises:
        InputError: the folder cannot be created or written, or another process holds it.
    """

    def __init__(self, directory: Path, what: str = "output folder") -> None:
        self.directory = Path(directory)
        self.what = what
        self._fd: int | None = None

    def __enter__(self) -> FolderLock:
        make_folder(self.directory, self.what)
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
        return self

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
        if self._fd is not None:
            # removed while still held: a later writer opens a new file (the inode check of
            # __enter__ catches one that opened this one in between)
            with contextlib.suppress(OSError):
                os.unlink(self.directory / LOCK_NAME)
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None
