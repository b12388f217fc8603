"""User files read with bounds: every byte count is checked before the bytes are read,
every image size before its pixels are decoded, every YAML document before its aliases are
expanded.

* :func:`read_bytes`: a regular file (never a FIFO, a device or a directory; opened without
  blocking) of at most ``limit`` bytes (:data:`MAX_FILE_BYTES` by default), read whole.
* :func:`load_yaml`, :func:`load_yaml_file`: YAML parsed strictly (duplicate keys refused,
  ``1e-6`` a number as in YAML 1.2) with at most :data:`MAX_NODES` values once aliases are
  expanded (a "billion laughs" is refused before it is built) and a bounded nesting depth.
* :func:`image_size`: the pixel size an image file declares in its header (PNG, JPEG, BMP,
  GIF, WebP, TIFF, PNM), read before decoding, so that :func:`decode_image` refuses an image
  of more than :data:`MAX_IMAGE_PIXELS` pixels (a decompression bomb) before it takes memory.
"""

from __future__ import annotations

import contextlib
import errno
import itertools
import os
import re
import secrets
import stat
import struct
import sys
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from legvs.errors import MAX_INT_DIGITS, InputError, LongInteger, long_integer_or_int, quote

#: Largest user file read whole (scenario, calibration, request) [bytes].
MAX_FILE_BYTES = 16 * 1024 * 1024
#: Largest image file read [bytes] (a 33-megapixel photograph fits easily).
MAX_IMAGE_BYTES = 256 * 1024 * 1024
#: Most pixels of an image decoded (a 8192 x 4096 image), and so at most 96 MiB as 8-bit RGB.
MAX_IMAGE_PIXELS = 8192 * 4096
#: Most nodes a YAML document may hold once its aliases (``*anchor``) are expanded.
MAX_NODES = 100_000


def read_bytes(path: str | Path, what: str = "file", limit: int = MAX_FILE_BYTES) -> bytes:
    """The content of a regular file of at most ``limit`` bytes.

    The file is opened without blocking and without following a FIFO's writer, its type and
    size are checked on the open descriptor, and at most ``limit + 1`` bytes are read (a file
    that grows meanwhile is still refused).

    Raises:
        InputError: ``<path>: expected a readable <what>, got ...`` for a missing or
            unreadable file, a directory, a FIFO, a device or a file larger than ``limit``.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        reason = "a directory" if exc.errno == errno.EISDIR else exc.strerror
        raise InputError(f"{path}: expected a readable {what}, got {reason}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            if stat.S_ISFIFO(st.st_mode):
                kind = "a FIFO (named pipe)"
            elif stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode):
                kind = "a device"
            raise InputError(f"{path}: expected a readable {what}, got {kind}")
        if st.st_size > limit:
            raise InputError(
                f"{path}: expected a {what} of at most {limit} bytes, got {st.st_size} bytes"
            )
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise InputError(f"{path}: expected a {what} of at most {limit} bytes, got more")
    except OSError as exc:
        raise InputError(f"{path}: expected a readable {what}, got {exc.strerror}") from None
    finally:
        os.close(fd)
    return b"".join(chunks)


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Silence what C libraries (libpng, OpenCV, FFmpeg) print on file descriptor 2: the
    error legvs raises says what went wrong, in one line."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def decode_image(
    path: str | Path, what: str, flags: int | None = None, limit: int = MAX_IMAGE_PIXELS
) -> Any:
    """Read an image file with bounds and decode it with OpenCV (``cv2.imdecode``).

    The file is read bounded (:data:`MAX_IMAGE_BYTES`, :func:`read_bytes`), its declared
    size checked (:func:`check_image_size`, at most ``limit`` pixels) before any pixel is
    decoded, and the decoder's own messages silenced.

    Args:
        path: The image file.
        what: How to name it in errors (a scenario key such as ``target.image``, or the
            path itself), before the path.
        flags: ``cv2.IMREAD_*`` (default ``IMREAD_COLOR``: BGR).

    Raises:
        InputError: ``<path>: expected ...`` for a missing, unreadable, unknown, too large
            or undecodable image.
    """
    import cv2
    import numpy as np

    source = str(path) if what == str(path) else f"{what}: {path}"
    data = read_bytes(path, f"image file ({what})", MAX_IMAGE_BYTES)
    check_image_size(data, source, limit)
    with quiet_stderr():
        try:
            img = cv2.imdecode(
                np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR if flags is None else flags
            )
        except cv2.error:
            img = None
    if img is None or img.size == 0:
        raise InputError(f"{source}: expected a readable image, got data that cannot be decoded")
    return img


def image_size(data: bytes) -> tuple[int, int] | None:
    """``(width, height)`` [pixel] an image file declares in its header, or None for a
    format not recognized (PNG, JPEG, BMP, GIF, WebP, TIFF and PNM are)."""
    try:
        return _image_size(data)
    except (struct.error, IndexError, ValueError):
        return None


def _image_size(d: bytes) -> tuple[int, int] | None:
    if d[:8] == b"\x89PNG\r\n\x1a\n" and d[12:16] == b"IHDR":
        return struct.unpack(">II", d[16:24])
    if d[:2] == b"\xff\xd8":  # JPEG: the first start-of-frame marker holds the size
        i = 2
        while i + 9 < len(d):
            if d[i] != 0xFF:
                i += 1
                continue
            marker = d[i + 1]
            if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7 or marker == 0xFF:
                i += 1 if marker == 0xFF else 2
                continue
            length = struct.unpack(">H", d[i + 2 : i + 4])[0]
            if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
                h, w = struct.unpack(">HH", d[i + 5 : i + 9])
                return w, h
            i += 2 + length
        return None
    if d[:2] == b"BM":
        w, h = struct.unpack("<ii", d[18:26])
        return abs(w), abs(h)
    if d[:6] in (b"GIF87a", b"GIF89a"):
        return struct.unpack("<HH", d[6:10])
    if d[:4] == b"RIFF" and d[8:12] == b"WEBP":
        chunk = d[12:16]
        if chunk == b"VP8X":
            w = 1 + int.from_bytes(d[24:27], "little")
            h = 1 + int.from_bytes(d[27:30], "little")
            return w, h
        if chunk == b"VP8L":
            b = int.from_bytes(d[21:25], "little")
            return 1 + (b & 0x3FFF), 1 + ((b >> 14) & 0x3FFF)
        if chunk == b"VP8 ":
            w, h = struct.unpack("<HH", d[26:30])
            return w & 0x3FFF, h & 0x3FFF
        return None
    if d[:4] in (b"II*\x00", b"MM\x00*"):
        return _tiff_size(d)
    m = re.match(rb"P[1-6]\s+(?:#[^\n]*\s+)*(\d+)\s+(?:#[^\n]*\s+)*(\d+)", d[:512])
    if m:
        return int(m.group(1)), int(m.group(2))
    return None


def _tiff_size(d: bytes) -> tuple[int, int] | None:
    end = "<" if d[:2] == b"II" else ">"
    (ifd,) = struct.unpack(end + "I", d[4:8])
    (n,) = struct.unpack(end + "H", d[ifd : ifd + 2])
    size: dict[int, int] = {}
    for k in range(n):
        tag, typ, _, value = struct.unpack(end + "HHI4s", d[ifd + 2 + 12 * k : ifd + 14 + 12 * k])
        if tag in (256, 257):
            fmt = "H" if typ == 3 else "I"
            size[tag] = struct.unpack(end + fmt, value[: struct.calcsize(fmt)])[0]
    return (size[256], size[257]) if len(size) == 2 else None


def check_image_size(data: bytes, source: str, limit: int = MAX_IMAGE_PIXELS) -> tuple[int, int]:
    """The declared size of an image file, checked before it is decoded.

    Raises:
        InputError: ``<source>: expected a readable image ..., got ...`` for a format whose
            header is not recognized, or more than ``limit`` pixels.
    """
    size = image_size(data)
    if size is None:
        raise InputError(
            f"{source}: expected a readable image (PNG, JPEG, BMP, GIF, WebP, TIFF or PNM), "
            "got data of another kind"
        )
    w, h = size
    if w < 1 or h < 1 or w * h > limit:
        raise InputError(
            f"{source}: expected a readable image of at most {limit} pixels, got {w}x{h}"
        )
    return w, h


_INT_TAG, _FLOAT_TAG = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader refusing duplicated keys (instead of keeping the last) and
    documents whose aliases expand beyond :data:`MAX_NODES` nodes (a "billion laughs")."""

    def compose_document(self) -> yaml.Node | None:
        node = super().compose_document()  # aliases are shared nodes here: cheap
        if node is not None:
            _check_expansion(node)
        return node

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set[object] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)  # type: ignore[no-untyped-call]
            if isinstance(key, typing.Hashable) and key in seen:
                line = key_node.start_mark.line + 1
                raise InputError(f"line {line}: expected each key once, got {quote(key)} twice")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


# Numbers as YAML 1.2 reads them, not YAML 1.1 (PyYAML's): ``1e-6`` is a number (1.1: a
# string), ``1:2`` a string (1.1: the sexagesimal 62), ``010`` ten (1.1: octal 8); an integer
# literal longer than Python's integer-string limit is a LongInteger token, refused by the
# key that holds it (never a ValueError while parsing).
_StrictLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag not in (_INT_TAG, _FLOAT_TAG)]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_StrictLoader.add_implicit_resolver(
    _INT_TAG,
    re.compile(r"^(?:[-+]?[0-9][0-9_]*|0x[0-9a-fA-F_]+|0o[0-7_]+)$"),
    list("-+0123456789"),
)
_StrictLoader.add_implicit_resolver(
    _FLOAT_TAG,
    re.compile(
        r"^(?:[-+]?(?:[0-9][0-9_]*\.[0-9_]*|\.[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+0123456789."),
)


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int | LongInteger:
    text = str(loader.construct_scalar(node)).replace("_", "")
    if text.startswith(("0x", "0o")):
        digits = len(text) - 2
        return LongInteger(digits) if digits > MAX_INT_DIGITS else int(text, 0)
    return long_integer_or_int(text)


_StrictLoader.add_constructor(_INT_TAG, _construct_int)


def _check_expansion(root: yaml.Node) -> None:
    """Count the nodes of ``root`` with every alias expanded, memoized by node (linear).

    Raises:
        InputError: more than :data:`MAX_NODES`, or an alias inside its own anchor.
    """
    sizes: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    open_: set[int] = set()
    while stack:
        node, children_done = stack.pop()
        if id(node) in sizes:
            continue
        kids: list[yaml.Node] = []
        if isinstance(node, yaml.SequenceNode):
            kids = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            kids = [n for pair in node.value for n in pair]
        if not children_done:
            if id(node) in open_:
                raise InputError("expected no alias inside its own anchor, got a recursive one")
            open_.add(id(node))
            stack.append((node, True))
            stack.extend((k, False) for k in kids if id(k) not in sizes)
            continue
        open_.discard(id(node))
        sizes[id(node)] = total = 1 + sum(sizes.get(id(k), 0) for k in kids)
        if total > MAX_NODES:
            line = node.start_mark.line + 1
            raise InputError(
                f"line {line}: expected at most {MAX_NODES} values once aliases are expanded, "
                "got more (nested anchors)"
            )


def _yaml_error(exc: yaml.YAMLError) -> str:
    """One line: the problem and where it is."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return f"{problem}{where}"


def load_yaml(text: str, source: str) -> Any:
    """Parse YAML text strictly (duplicate keys refused); errors are one line.

    Raises:
        InputError: ``<source>: expected valid YAML, got ...``.
    """
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        raise InputError(f"{source}: expected valid YAML, got {_yaml_error(exc)}") from None
    except RecursionError:
        raise InputError(f"{source}: expected valid YAML, got nesting too deep") from None


def load_yaml_file(path: str | Path, what: str = "YAML file") -> Any:
    """Read (bounded: :func:`read_bytes`) and parse a YAML file (UTF-8 text); ``what`` names it
    in errors.

    Raises:
        InputError: unreadable, not a regular file, too large, not text, or invalid YAML,
            naming the file.
    """
    data = read_bytes(path, what)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: expected a {what} (text), got binary data") from None
    return load_yaml(text, str(path))


def file_path(value: str, source: str) -> Path:
    """A file named in a scenario: relative to the scenario file (the working directory for
    a mapping with no file), made absolute so that it does not depend on where legvs runs."""
    rel = Path(value)
    base = Path(source).parent if source != "<scenario>" else Path.cwd()
    return (rel if rel.is_absolute() else base / rel).absolute()


def yaml_value(text: str, what: str) -> Any:
    """One YAML value given on a command line (``--set key=VALUE``)."""
    return load_yaml(text, what)


# Files created for writing, without following links (the writers of legvs.records and of
# the lower stages, e.g. calibration files, share them).

_counter = itertools.count()

#: Flags of a file created for writing: a new regular file, never an existing name, never
#: through a link.
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC


def temporary_path(path: Path) -> Path:
    """A fresh temporary name beside ``path``, with its suffix (for :func:`os.replace`);
    its random part makes it unguessable, so that no link can be planted there in advance."""
    tag = f"{os.getpid()}-{next(_counter)}{secrets.token_hex(4)}"
    return path.with_name(f".{path.stem}.tmp{tag}{path.suffix}")


def create_temporary(path: Path) -> tuple[Path, int]:
    """A temporary file beside ``path`` created exclusively (:data:`_CREATE`), and its
    open descriptor (write-only).

    Raises:
        OSError: the folder cannot take it.
    """
    for _ in range(100):
        tmp = temporary_path(path)
        try:
            return tmp, os.open(tmp, _CREATE, 0o644)
        except FileExistsError:  # taken (or planted): another name
            continue
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(path))


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def replacing(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path that replaces ``path`` atomically when the block ends without error.

    The yielded path names an empty regular file this call created (exclusively, without
    following a link: :func:`create_temporary`), for a library that writes by name. Write
    the whole file there; on success it is synced to disk and renamed to ``path``
    (:func:`os.replace`, which replaces a link at ``path`` instead of following it); on any
    exception (``KeyboardInterrupt`` included) it is removed and ``path`` is left as it was.

    Raises:
        InputError: the folder cannot be written (full disk, read-only, permissions).
    """
    final = Path(path)
    tmp: Path | None = None
    try:
        tmp, fd = create_temporary(final)  # ours: a regular file, not a planted link
        os.close(fd)
        yield tmp
        _fsync(tmp)
        os.replace(tmp, final)
        _fsync(final.parent)  # the rename itself survives a power cut
    except OSError as exc:
        raise InputError(f"{final}: expected a writable file, got {_reason(exc)}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                tmp.unlink()


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__
