"""Camera calibration files (OpenCV and ROS) and lens undistortion.

Two formats are read, with their lens distortion:

* OpenCV ``FileStorage`` YAML or XML, as written by OpenCV's calibration sample:
  ``camera_matrix`` (a 3x3 ``opencv-matrix``), ``distortion_coefficients`` (4, 5, 8, 12 or
  14 numbers, OpenCV's order ``k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]``),
  ``image_width``, ``image_height``;
* ROS ``camera_info`` YAML (``camera_calibration``'s output): ``camera_matrix.data`` (9
  numbers, row-major), ``distortion_model`` (``plumb_bob``: 5 numbers, or
  ``rational_polynomial``: 8), ``distortion_coefficients.data``, ``image_width``,
  ``image_height``.

Both formats put the pixel centres at integer coordinates, like
:mod:`legvs.camera.intrinsics`, so the camera matrix
``K = [[px, 0, u0], [0, py, v0], [0, 0, 1]]`` is used as it is.

Undistortion of image points (:meth:`Calibration.undistort_points`) inverts the distortion
model with ``cv2.undistortPointsIter``, a fixed-point iteration: :data:`UNDISTORT_ITERATIONS`
iterations or a change below :data:`UNDISTORT_EPS`, instead of OpenCV's default of 5
iterations (``cv2.undistortPoints``), which leaves up to about 0.1 px of error in the
corners of a wide-angle lens. Over a 640x480 image with ``k1 = -0.3, k2 = 0.1`` (strong
barrel distortion), the round trip ``projectPoints`` -> ``undistort_points`` is exact to
1e-12 px with these settings, against 0.044 px with OpenCV's default 5 iterations (10
iterations: 6e-5 px; ``tests/camera/test_calibration.py`` checks 1e-6 px).
Regions (dense targets) are undistorted by remapping the image
(:meth:`Calibration.undistort_image`), see :meth:`legvs.targets.Target.measure`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.core.files import load_yaml, read_bytes
from legvs.errors import InputError, quote

#: Iteration budget and convergence threshold (normalized units) of the undistortion.
UNDISTORT_ITERATIONS = 50
UNDISTORT_EPS = 1e-12

#: Number of distortion coefficients OpenCV accepts (0: none).
OPENCV_DISTORTION_LENGTHS = (0, 4, 5, 8, 12, 14)
#: ROS ``distortion_model`` values read, and their number of coefficients.
ROS_DISTORTION_MODELS = {"plumb_bob": 5, "rational_polynomial": 8}

#: Largest calibration file read [bytes] (a real one is about 1 kB).
MAX_CALIBRATION_BYTES = 1024 * 1024
#: Largest image side of a calibration [pixel].
MAX_IMAGE_SIDE = 65536
#: Focal lengths accepted, in pixels: from a field of view of about 179.9 degrees across the
#: image to 1e6 px (a 0.1 degree telephoto across 2000 px).
MAX_FOCAL_PX = 1e6
#: Largest magnitude of a distortion coefficient (real lenses: below 1e3, rational models
#: included).
MAX_DISTORTION = 1e4


@dataclass(frozen=True, eq=False)  # arrays: compared by identity
class Calibration:
    """A calibrated camera: pinhole intrinsics, lens distortion and image size.

    Attributes:
        camera_matrix: ``(3, 3)`` ``K = [[px, 0, u0], [0, py, v0], [0, 0, 1]]`` [pixel].
        distortion: ``(n,)`` OpenCV distortion coefficients (``n`` in
            :data:`OPENCV_DISTORTION_LENGTHS`; all zero or empty: none).
        width, height: Image size [pixel].
        source: The file it was read from (named in error messages), or ``""``.
    """

    camera_matrix: np.ndarray
    distortion: np.ndarray
    width: int
    height: int
    source: str = ""

    def __post_init__(self) -> None:
        where = f"{self.source}: " if self.source else ""
        K = np.asarray(self.camera_matrix, dtype=float)
        d = np.asarray(self.distortion, dtype=float).reshape(-1)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise InputError(f"{where}camera_matrix: expected a finite 3x3 matrix, got {K.shape}")
        for key, v in (("image_width", self.width), ("image_height", self.height)):
            if (
                isinstance(v, bool)
                or not isinstance(v, int | np.integer)
                or not 0 < v <= MAX_IMAGE_SIDE
            ):
                raise InputError(
                    f"{where}{key}: expected an integer in 1..{MAX_IMAGE_SIDE} [pixel], "
                    f"got {quote(v)}"
                )
        low = 1e-3 * max(self.width, self.height)  # a field of view below 180 degrees
        if not (low <= K[0, 0] <= MAX_FOCAL_PX and low <= K[1, 1] <= MAX_FOCAL_PX):
            raise InputError(
                f"{where}camera_matrix: expected focal lengths fx, fy in [{low:g}, "
                f"{MAX_FOCAL_PX:g}] px, got fx={K[0, 0]:g}, fy={K[1, 1]:g}"
            )
        if K[0, 1] != 0 or np.any(K[2] != (0.0, 0.0, 1.0)) or K[1, 0] != 0:
            raise InputError(
                f"{where}camera_matrix: expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] "
                f"(no skew), got {K.round(6).tolist()}"
            )
        if len(d) not in OPENCV_DISTORTION_LENGTHS or not np.all(np.isfinite(d)):
            raise InputError(
                f"{where}distortion_coefficients: expected {OPENCV_DISTORTION_LENGTHS[1:]} "
                f"finite numbers, got {len(d)}"
            )
        if np.any(np.abs(d) > MAX_DISTORTION):
            raise InputError(
                f"{where}distortion_coefficients: expected magnitudes at most "
                f"{MAX_DISTORTION:g}, got {float(np.abs(d).max()):g}"
            )
        if not (-0.5 <= K[0, 2] <= self.width - 0.5 and -0.5 <= K[1, 2] <= self.height - 0.5):
            raise InputError(
                f"{where}camera_matrix: expected the principal point (cx, cy) inside the "
                f"{self.width}x{self.height} image, got ({K[0, 2]:g}, {K[1, 2]:g})"
            )
        K.flags.writeable = False
        d.flags.writeable = False
        object.__setattr__(self, "camera_matrix", K)
        object.__setattr__(self, "distortion", d)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))

    @classmethod
    def from_intrinsics(cls, intrinsics: Intrinsics, distortion: npt.ArrayLike = ()) -> Calibration:
        """The calibration of a pinhole camera (no distortion unless given)."""
        i = intrinsics
        K = np.array([[i.px, 0.0, i.u0], [0.0, i.py, i.v0], [0.0, 0.0, 1.0]])
        return cls(K, np.asarray(distortion, dtype=float), i.width, i.height)

    def intrinsics(self) -> Intrinsics:
        """The pinhole part, as :class:`legvs.camera.intrinsics.Intrinsics` (distortion dropped)."""
        K = self.camera_matrix
        return Intrinsics(
            float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]), self.width, self.height
        )

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return bool(np.any(self.distortion != 0))

    def undistort_points(self, uv: npt.ArrayLike) -> np.ndarray:
        """Image points ``(N, 2)`` [pixel] -> undistorted normalized coordinates ``(N, 2)``.

        ``x = (u - u0) / px`` after inverting the distortion model (iterative, see the
        module docstring); without distortion this is :meth:`Intrinsics.to_normalized`.
        """
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        if not self.has_distortion or len(uv) == 0:
            return self.intrinsics().to_normalized(uv)
        import cv2

        stop = cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS
        criteria = (stop, UNDISTORT_ITERATIONS, UNDISTORT_EPS)
        out = cv2.undistortPoints(
            uv.reshape(-1, 1, 2), self.camera_matrix, self.distortion, criteria=criteria
        )
        return out.reshape(-1, 2).astype(float)

    def distort_points(self, xy: npt.ArrayLike) -> np.ndarray:
        """Normalized coordinates ``(N, 2)`` -> distorted image points ``(N, 2)`` [pixel]."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if not self.has_distortion or len(xy) == 0:
            return self.intrinsics().to_pixels(xy)
        import cv2

        p = np.c_[xy, np.ones(len(xy))]
        uv, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), self.camera_matrix, self.distortion)
        return uv.reshape(-1, 2)

    def undistort_image(self, image: np.ndarray) -> np.ndarray:
        """The image an ideal pinhole camera with the same ``K`` would see (bilinear remap).

        Pixels that map outside the original image are white (the background of the
        targets), so they never pass the dark-ink threshold.
        """
        if not self.has_distortion:
            return image
        import cv2

        mx, my = self._maps()
        return cv2.remap(
            image, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=255
        )

    def _maps(self) -> tuple[np.ndarray, np.ndarray]:
        cache = self.__dict__.get("_map_cache")
        if cache is None:
            import cv2

            size = (self.width, self.height)
            K, d = self.camera_matrix, self.distortion
            cache = cv2.initUndistortRectifyMap(K, d, None, K, size, cv2.CV_32FC1)
            object.__setattr__(self, "_map_cache", cache)
        return cache

    def check_frame(self, shape: tuple[int, ...], what: str) -> None:
        """Raise :class:`InputError` unless a frame of ``shape`` has the calibrated size, or
        an integer multiple of it (a frame rendered supersampled, area-averaged when measured)."""
        h, w = int(shape[0]), int(shape[1])
        k = w // self.width if self.width else 0
        if k < 1 or (w, h) != (k * self.width, k * self.height):
            where = f"{self.source}: " if self.source else ""
            raise InputError(
                f"{where}image_width/image_height: expected frames of the calibrated size "
                f"{self.width}x{self.height}, got {w}x{h} ({what})"
            )


# -- reading ----------------------------------------------------------------------------------
def _fail(path: Path, key: str, expected: str, got: object) -> InputError:
    return InputError(f"{path}: {key}: expected {expected}, got {quote(got)}")


def _size(path: Path, key: str, value: object) -> int:
    if isinstance(value, float) and value.is_integer() and abs(value) <= MAX_IMAGE_SIDE:
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 < value <= MAX_IMAGE_SIDE:
        raise _fail(path, key, f"an integer in 1..{MAX_IMAGE_SIDE} [pixel]", value)
    return value


def _numbers(path: Path, key: str, value: object, n: int | tuple[int, ...]) -> np.ndarray:
    sizes = (n,) if isinstance(n, int) else n
    try:
        a = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise _fail(path, key, f"a list of {' or '.join(map(str, sizes))} numbers", value) from None
    if a.size > 64:  # not a calibration's (and not worth formatting)
        raise _fail(path, key, f"{' or '.join(map(str, sizes))} numbers", f"{a.size} numbers")
    if len(a) not in sizes or not np.all(np.isfinite(a)):
        shown = value if len(str(value)) < 80 else f"{len(a)} numbers"
        raise _fail(path, key, f"{' or '.join(map(str, sizes))} finite numbers", shown)
    return a


def _read_opencv(path: Path, text: str) -> Calibration:
    import cv2

    fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    try:
        if not fs.isOpened():
            raise InputError(f"{path}: expected an OpenCV FileStorage YAML/XML file, got none")

        def node(key: str) -> object:
            n = fs.getNode(key)
            if n.empty() or n.isNone():
                raise _fail(path, key, "a value", "missing key")
            return n

        K = node("camera_matrix").mat()  # type: ignore[attr-defined]
        if K is None:
            raise _fail(path, "camera_matrix", "an opencv-matrix", "not a matrix")
        if K.shape != (3, 3):
            raise _fail(path, "camera_matrix", "a 3x3 matrix", f"{K.shape[0]}x{K.shape[1]}")
        dn = fs.getNode("distortion_coefficients")
        if dn.empty() or dn.isNone():
            d = np.zeros(0)
        else:
            dm = dn.mat()
            if dm is None:
                raise _fail(path, "distortion_coefficients", "an opencv-matrix", "not a matrix")
            d = _numbers(path, "distortion_coefficients", dm, OPENCV_DISTORTION_LENGTHS[1:])
        sizes = {}
        for key in ("image_width", "image_height"):
            n = node(key)
            value = n.real() if n.isInt() or n.isReal() else (n.string() or None)  # type: ignore[attr-defined]
            sizes[key] = _size(path, key, value)
    finally:
        fs.release()
    return Calibration(K, d, sizes["image_width"], sizes["image_height"], str(path))


def _read_ros(path: Path, data: object) -> Calibration:
    if not isinstance(data, dict):
        raise _fail(path, "camera_info", "a mapping", type(data).__name__)
    for key in ("camera_matrix", "image_width", "image_height"):
        if key not in data:
            raise _fail(path, key, "a value", "missing key")

    def matrix(key: str, n: int | tuple[int, ...]) -> np.ndarray:
        m = data[key]
        if not isinstance(m, dict) or "data" not in m:
            raise _fail(path, f"{key}.data", "a list of numbers", m)
        return _numbers(path, f"{key}.data", m["data"], n)

    K = matrix("camera_matrix", 9).reshape(3, 3)
    d = np.zeros(0)
    if data.get("distortion_coefficients") is not None:
        model = data.get("distortion_model", "plumb_bob")
        if not isinstance(model, str) or model not in ROS_DISTORTION_MODELS:
            raise _fail(path, "distortion_model", f"one of {list(ROS_DISTORTION_MODELS)}", model)
        d = matrix("distortion_coefficients", ROS_DISTORTION_MODELS[model])
    w = _size(path, "image_width", data["image_width"])
    h = _size(path, "image_height", data["image_height"])
    return Calibration(K, d, w, h, str(path))


def load_calibration(path: str | Path) -> Calibration:
    """Read an OpenCV (YAML/XML) or ROS ``camera_info`` (YAML) calibration file.

    The file is read whole once, bounded (:data:`MAX_CALIBRATION_BYTES`, a regular file:
    never a FIFO or a device), and parsed from memory; ROS YAML is parsed strictly and with
    aliases bounded (:func:`legvs.core.files.load_yaml`).

    The format is recognized from the content: XML, or YAML with OpenCV's ``%YAML:1.0``
    header or ``!!opencv-matrix`` tags, is read with ``cv2.FileStorage``; other YAML as ROS
    ``camera_info``.

    Raises:
        InputError: ``"<file>: <key>: expected ..., got ..."`` for a missing, unreadable,
            malformed or inconsistent file (wrong matrix size, non-positive focal length,
            principal point outside the image, unknown distortion model).
    """
    path = Path(path)
    text = read_bytes(path, "calibration file", MAX_CALIBRATION_BYTES).decode("utf-8", "replace")
    head = text.lstrip()[:200]
    if (
        head.startswith("<?xml")
        or head.startswith("<opencv_storage")
        or head.startswith("%YAML")
        or "!!opencv-matrix" in text
    ):
        try:
            return _read_opencv(path, text)
        except InputError:
            raise
        except Exception as exc:  # cv2.error: a syntax error in the file
            raise InputError(
                f"{path}: expected a valid OpenCV FileStorage file, got {_cv_reason(exc)}"
            ) from None
    return _read_ros(path, load_yaml(text, str(path)))


def _cv_reason(exc: Exception) -> str:
    """One line of what OpenCV's parser said (its message, else the exception's type)."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    useful = [ln for ln in lines if "returned a result with an exception set" not in ln]
    if isinstance(exc.__cause__ or exc.__context__, Exception) and not useful:
        return _cv_reason(exc.__cause__ or exc.__context__)  # type: ignore[arg-type]
    return quote(useful[-1]) if useful else "a file OpenCV cannot parse"


def mujoco_camera(cal: Calibration, key: str = "camera.calibration") -> tuple[int, int, float]:
    """``(width, height, fovy_deg)`` of the MuJoCo camera that renders through ``cal``.

    MuJoCo renders an ideal pinhole with square pixels and the principal point at the image
    centre, so only such a calibration can be simulated.

    Raises:
        InputError: when ``cal`` has distortion, non-square pixels or an off-centre
            principal point (tolerance 1e-6 relative, 1e-3 px).
    """
    K = cal.camera_matrix
    centre = ((cal.width - 1) / 2.0, (cal.height - 1) / 2.0)
    if (
        cal.has_distortion
        or abs(K[0, 0] - K[1, 1]) > 1e-6 * K[1, 1]
        or abs(K[0, 2] - centre[0]) > 1e-3
        or abs(K[1, 2] - centre[1]) > 1e-3
    ):
        raise InputError(
            f"{key}: expected for the mujoco backend a pinhole calibration without distortion, "
            f"fx = fy and the principal point at the image centre {centre}, got "
            f"{cal.source or 'a calibration'} with fx={K[0, 0]:g}, fy={K[1, 1]:g}, "
            f"(cx, cy)=({K[0, 2]:g}, {K[1, 2]:g}), distortion {cal.distortion.tolist()}"
        )
    fovy = math.degrees(2.0 * math.atan(0.5 * cal.height / K[1, 1]))
    return cal.width, cal.height, fovy


def write_opencv(path: str | Path, cal: Calibration) -> None:
    """Write ``cal`` as OpenCV ``FileStorage`` YAML or XML (by the file's extension)."""
    import cv2

    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", cal.width)
    fs.write("image_height", cal.height)
    fs.write("camera_matrix", np.array(cal.camera_matrix))
    d = cal.distortion if len(cal.distortion) else np.zeros(5)  # OpenCV writes no empty matrix
    fs.write("distortion_coefficients", np.array(d).reshape(-1, 1))
    fs.release()


def write_ros(path: str | Path, cal: Calibration, name: str = "camera") -> None:
    """Write ``cal`` as ROS ``camera_info`` YAML (``plumb_bob`` or ``rational_polynomial``)."""
    import yaml

    n = len(cal.distortion)
    if n > 8:
        raise InputError(f"distortion: expected at most 8 coefficients for ROS, got {n}")
    d = list(map(float, cal.distortion)) + [0.0] * ((5 if n <= 5 else 8) - n)
    model = "plumb_bob" if len(d) == 5 else "rational_polynomial"
    K = [float(x) for x in cal.camera_matrix.ravel()]
    P = [K[0], 0.0, K[2], 0.0, 0.0, K[4], K[5], 0.0, 0.0, 0.0, 1.0, 0.0]
    data = {
        "image_width": cal.width,
        "image_height": cal.height,
        "camera_name": name,
        "camera_matrix": {"rows": 3, "cols": 3, "data": K},
        "distortion_model": model,
        "distortion_coefficients": {"rows": 1, "cols": len(d), "data": d},
        "rectification_matrix": {"rows": 3, "cols": 3, "data": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]},
        "projection_matrix": {"rows": 3, "cols": 4, "data": P},
    }
    Path(path).write_text(yaml.safe_dump(data, sort_keys=False))
