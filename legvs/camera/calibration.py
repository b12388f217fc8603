"""Camera calibration files (OpenCV and ROS) and lens undistortion.

Two formats are read, with their lens distortion:

* OpenCV ``FileStorage`` YAML or XML, as written by OpenCV's calibration sample:
  ``camera_matrix`` (a 3x3 ``opencv-matrix``), ``distortion_coefficients`` (4, 5, 8, 12 or
  14 numbers, OpenCV's order ``k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]``),
  ``image_width``, ``image_height``;
* ROS ``camera_info`` YAML (``camera_calibration``'s output) and ``sensor_msgs/CameraInfo``
  messages (:func:`from_camera_info`): ``camera_matrix.data`` (``K``, 9 numbers, row-major),
  ``distortion_model`` (``plumb_bob``: 5 numbers, ``rational_polynomial``: 8,
  ``equidistant``, the fisheye model: 4; no numbers: no distortion),
  ``distortion_coefficients.data``, ``rectification_matrix.data`` (``R``, a rotation),
  ``projection_matrix.data`` (``P``, 3x4: the rectified image's camera ``P[:, :3]``),
  ``image_width``, ``image_height``, and the message's ``binning_x``, ``binning_y`` and
  ``roi`` (``x_offset``, ``y_offset``, ``width``, ``height``, ``do_rectify``; also read
  from and written to YAML when not the defaults). An all-zero ``R`` or ``P`` (a driver's
  "not calibrated") is kept as it is and stands for the identity and ``[K | 0]``.

Both formats put the pixel centres at integer coordinates, like
:mod:`legvs.camera.intrinsics`, so the camera matrix
``K = [[px, 0, u0], [0, py, v0], [0, 0, 1]]`` is used as it is.

Which images a calibration describes (:meth:`Calibration.image_camera`): ROS's ``K``, ``P``,
width and height are those of the full sensor; the images published are the region
``roi`` of it, binned by ``binning_x x binning_y`` pixel blocks. A binned pixel ``i``
averages the full-resolution pixels ``b i .. b i + b - 1``, centred at ``b i + (b - 1)/2``,
so the images' camera is ``fx' = fx / bx``, ``cx' = (cx - x_offset - (bx - 1)/2) / bx``
(likewise along y) with the same distortion; ROS's ``image_geometry`` drops the
``(b - 1)/2`` term (a quarter pixel at ``b = 2``). A rectified stream (``image_rect``,
:attr:`Calibration.stream` ``"rectified"``) is an ideal pinhole with ``P[:, :3]`` in place of
``K`` and no distortion; its camera frame is the raw camera's rotated by ``R`` (the
identity for a monocular camera), so the twists are in that frame.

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

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.core.files import load_yaml, read_bytes, replacing
from legvs.errors import InputError, quote, representable

#: Iteration budget and convergence threshold (normalized units) of the undistortion.
UNDISTORT_ITERATIONS = 50
UNDISTORT_EPS = 1e-12

#: Number of distortion coefficients OpenCV accepts (0: none).
OPENCV_DISTORTION_LENGTHS = (0, 4, 5, 8, 12, 14)
#: ROS ``distortion_model`` values read, and their number of coefficients.
ROS_DISTORTION_MODELS = {"plumb_bob": 5, "rational_polynomial": 8, "equidistant": 4}
#: Values of :attr:`Calibration.model`: OpenCV's radial-tangential family (any of
#: :data:`OPENCV_DISTORTION_LENGTHS`), its ROS names, and the fisheye (equidistant) model.
DISTORTION_MODELS = ("opencv", *ROS_DISTORTION_MODELS)
#: Values of :attr:`Calibration.stream`: the raw images, or the rectified ones (``P``).
STREAMS = ("raw", "rectified")
#: Largest binning factor read.
MAX_BINNING = 64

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

    The first five fields describe a plain calibration (OpenCV's files, a pinhole); the
    others keep what a ROS ``camera_info`` says besides, so that :func:`write_ros` writes
    what :func:`load_calibration` read. Every method works on the images as delivered,
    :meth:`image_camera` (binning, ROI and the stream applied).

    Attributes:
        camera_matrix: ``(3, 3)`` ``K = [[px, 0, u0], [0, py, v0], [0, 0, 1]]`` [pixel]
            (ROS: of the full sensor).
        distortion: ``(n,)`` distortion coefficients of :attr:`model` (all zero or empty:
            none).
        width, height: Image size [pixel] (ROS: of the full sensor).
        source: The file it was read from (named in error messages), or ``""``.
        model: One of :data:`DISTORTION_MODELS`: ``"opencv"`` (OpenCV's order
            ``k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]``), ``"plumb_bob"`` (5 of
            them), ``"rational_polynomial"`` (8) or ``"equidistant"`` (``k1 k2 k3 k4`` of
            OpenCV's fisheye model).
        rectification: ``(3, 3)`` ``R``, a rotation (default the identity; all zero: none).
        projection: ``(3, 4)`` ``P`` [pixel] (default ``[K | 0]``; all zero: none).
        binning: ``(bx, by)`` pixel blocks averaged into one published pixel (>= 1).
        roi: ``(x_offset, y_offset, width, height)`` of the published region [full-sensor
            pixel]; ``(0, 0, 0, 0)``: the whole sensor.
        roi_rectify: ROS's ``roi.do_rectify``.
        stream: One of :data:`STREAMS`: the images are the raw ones, or rectified (``P``).
        name: ROS's ``camera_name``.
    """

    camera_matrix: np.ndarray
    distortion: np.ndarray
    width: int
    height: int
    source: str = ""
    model: str = "opencv"
    rectification: np.ndarray | None = None
    projection: np.ndarray | None = None
    binning: tuple[int, int] = (1, 1)
    roi: tuple[int, int, int, int] = (0, 0, 0, 0)
    roi_rectify: bool = False
    stream: str = "raw"
    name: str = "camera"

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
        _check_pinhole(where, "camera_matrix", K, self.width, self.height)
        if self.model not in DISTORTION_MODELS:
            raise InputError(
                f"{where}distortion_model: expected one of {list(DISTORTION_MODELS)}, "
                f"got {quote(self.model)}"
            )
        lengths = _distortion_lengths(self.model)
        if len(d) not in lengths or not np.all(np.isfinite(d)):
            raise InputError(
                f"{where}distortion_coefficients: expected {' or '.join(map(str, lengths))} "
                f"finite numbers ({self.model}), got {len(d)}"
            )
        if np.any(np.abs(d) > MAX_DISTORTION):
            raise InputError(
                f"{where}distortion_coefficients: expected magnitudes at most "
                f"{MAX_DISTORTION:g}, got {float(np.abs(d).max()):g}"
            )
        R = np.eye(3) if self.rectification is None else self.rectification
        R = np.asarray(R, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)):
            raise InputError(
                f"{where}rectification_matrix: expected a finite 3x3 matrix, got {R.shape}"
            )
        if np.any(R != 0) and (np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0):
            raise InputError(
                f"{where}rectification_matrix: expected a rotation (R R^T = I, det 1), got "
                f"{R.round(6).tolist()}"
            )
        P = np.c_[K, np.zeros(3)] if self.projection is None else self.projection
        P = np.asarray(P, dtype=float)
        if P.shape != (3, 4) or not np.all(np.isfinite(P)):
            raise InputError(
                f"{where}projection_matrix: expected a finite 3x4 matrix, got {P.shape}"
            )
        if np.any(P != 0):
            _check_pinhole(where, "projection_matrix", P[:, :3], self.width, self.height)
        elif self.stream == "rectified":
            raise InputError(
                f"{where}projection_matrix: expected the rectified camera P for a rectified "
                "stream, got all zeros (not calibrated)"
            )
        self._check_region(where)
        for a in (K, d, R, P):
            a.flags.writeable = False
        object.__setattr__(self, "camera_matrix", K)
        object.__setattr__(self, "distortion", d)
        object.__setattr__(self, "rectification", R)
        object.__setattr__(self, "projection", P)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        object.__setattr__(self, "binning", (int(self.binning[0]), int(self.binning[1])))
        object.__setattr__(self, "roi", tuple(int(x) for x in self.roi))

    def _check_region(self, where: str) -> None:
        if self.stream not in STREAMS:
            raise InputError(
                f"{where}stream: expected one of {list(STREAMS)}, got {quote(self.stream)}"
            )
        b = self.binning
        if len(b) != 2 or not all(_is_int(x) and 1 <= x <= MAX_BINNING for x in b):
            raise InputError(
                f"{where}binning_x/binning_y: expected integers in 1..{MAX_BINNING} (0: 1), "
                f"got {quote(tuple(b))}"
            )
        r = self.roi
        if len(r) != 4 or not all(_is_int(x) and x >= 0 for x in r):
            raise InputError(
                f"{where}roi: expected x_offset, y_offset, width, height >= 0 [pixel], got "
                f"{quote(tuple(r))}"
            )
        x, y, w, h = r
        w, h = w or self.width - x, h or self.height - y
        if x + w > self.width or y + h > self.height or w < b[0] or h < b[1]:
            raise InputError(
                f"{where}roi: expected a region of at least one binned pixel inside the "
                f"{self.width}x{self.height} image, got x_offset={x}, y_offset={y}, "
                f"width={r[2]}, height={r[3]}"
            )
        if self.roi_rectify and self.stream == "rectified" and any(r):
            raise InputError(
                f"{where}roi.do_rectify: expected false for a rectified stream with a region "
                "(its rectified region is not computed), got true"
            )

    @classmethod
    def from_intrinsics(cls, intrinsics: Intrinsics, distortion: npt.ArrayLike = ()) -> Calibration:
        """The calibration of a pinhole camera (no distortion unless given)."""
        i = intrinsics
        K = np.array([[i.px, 0.0, i.u0], [0.0, i.py, i.v0], [0.0, 0.0, 1.0]])
        return cls(K, np.asarray(distortion, dtype=float), i.width, i.height)

    def with_stream(self, stream: str) -> Calibration:
        """The same calibration used for the ``"raw"`` or the ``"rectified"`` images."""
        return dataclasses.replace(self, stream=stream)

    @property
    def plain(self) -> bool:
        """True when the images are the calibrated ones (raw, no binning, whole sensor)."""
        return self.stream == "raw" and self.binning == (1, 1) and not any(self.roi)

    def image_camera(self) -> Calibration:
        """The plain calibration of the images as delivered (see the module docstring).

        ``K`` (or ``P[:, :3]`` for a rectified stream, with no distortion) moved into the
        region ``roi`` and scaled by ``1 / binning``; itself when :attr:`plain`.
        """
        if self.plain:
            return self
        cached = self.__dict__.get("_image_camera")
        if cached is not None:
            return cached
        rect = self.stream == "rectified"
        K = np.array((self.projection[:, :3] if rect else self.camera_matrix), dtype=float)
        (bx, by), (x, y, w, h) = self.binning, self.roi
        w, h = w or self.width - x, h or self.height - y
        K[0, 2] = (K[0, 2] - x - (bx - 1) / 2.0) / bx
        K[1, 2] = (K[1, 2] - y - (by - 1) / 2.0) / by
        K[0, 0] /= bx
        K[1, 1] /= by
        d = np.zeros(0) if rect else self.distortion
        model = "opencv" if rect else self.model
        cam = Calibration(K, d, w // bx, h // by, self.source, model, name=self.name)
        object.__setattr__(self, "_image_camera", cam)
        return cam

    def intrinsics(self) -> Intrinsics:
        """The pinhole part of the images, as :class:`legvs.camera.intrinsics.Intrinsics`
        (distortion dropped)."""
        c = self.image_camera()
        K = c.camera_matrix
        return Intrinsics(
            float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]), c.width, c.height
        )

    @property
    def has_distortion(self) -> bool:
        """True when the images have lens distortion (a non-zero coefficient)."""
        return bool(np.any(self.image_camera().distortion != 0))

    def undistort_points(self, uv: npt.ArrayLike) -> np.ndarray:
        """Image points ``(N, 2)`` [pixel] -> undistorted normalized coordinates ``(N, 2)``.

        ``x = (u - u0) / px`` after inverting the distortion model (iterative, see the
        module docstring); without distortion this is :meth:`Intrinsics.to_normalized`.
        """
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        c = self.image_camera()
        if not c.has_distortion or len(uv) == 0:
            return c.intrinsics().to_normalized(uv)
        import cv2

        stop = cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS
        criteria = (stop, UNDISTORT_ITERATIONS, UNDISTORT_EPS)
        pts = uv.reshape(-1, 1, 2)
        K, d = c.camera_matrix, c.distortion
        if c.model == "equidistant":
            out = cv2.fisheye.undistortPoints(pts, K, d, criteria=criteria)
        else:
            out = cv2.undistortPoints(pts, K, d, criteria=criteria)
        return out.reshape(-1, 2).astype(float)

    def distort_points(self, xy: npt.ArrayLike) -> np.ndarray:
        """Normalized coordinates ``(N, 2)`` -> distorted image points ``(N, 2)`` [pixel]."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        c = self.image_camera()
        if not c.has_distortion or len(xy) == 0:
            return c.intrinsics().to_pixels(xy)
        import cv2

        p = np.c_[xy, np.ones(len(xy))].reshape(-1, 1, 3)
        K, d, zero = c.camera_matrix, c.distortion, np.zeros(3)
        if c.model == "equidistant":
            uv, _ = cv2.fisheye.projectPoints(p, zero, zero, K, d)
        else:
            uv, _ = cv2.projectPoints(p, zero, zero, K, d)
        return uv.reshape(-1, 2)

    def undistort_image(self, image: np.ndarray) -> np.ndarray:
        """The image an ideal pinhole camera with the same ``K`` would see (bilinear remap).

        Pixels that map outside the original image are white (the background of the
        targets), so they never pass the dark-ink threshold.
        """
        if not self.has_distortion:
            return image
        import cv2

        mx, my = self.image_camera()._maps()
        return cv2.remap(
            image, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=255
        )

    def _maps(self) -> tuple[np.ndarray, np.ndarray]:
        cache = self.__dict__.get("_map_cache")
        if cache is None:
            import cv2

            size = (self.width, self.height)
            K, d = self.camera_matrix, self.distortion
            if self.model == "equidistant":
                cache = cv2.fisheye.initUndistortRectifyMap(K, d, np.eye(3), K, size, cv2.CV_32FC1)
            else:
                cache = cv2.initUndistortRectifyMap(K, d, None, K, size, cv2.CV_32FC1)
            object.__setattr__(self, "_map_cache", cache)
        return cache

    def check_frame(self, shape: tuple[int, ...], what: str) -> None:
        """Raise :class:`InputError` unless a frame of ``shape`` has the size of the images
        (:meth:`image_camera`), or an integer multiple of it (a frame rendered supersampled,
        area-averaged when measured)."""
        c = self.image_camera()
        h, w = int(shape[0]), int(shape[1])
        k = w // c.width if c.width else 0
        if k < 1 or (w, h) != (k * c.width, k * c.height):
            where = f"{self.source}: " if self.source else ""
            raise InputError(
                f"{where}image_width/image_height: expected frames of the calibrated size "
                f"{c.width}x{c.height}, got {w}x{h} ({what})"
            )


def _is_int(v: object) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


def _distortion_lengths(model: str) -> tuple[int, ...]:
    """The numbers of coefficients ``model`` accepts (0: no distortion)."""
    if model == "opencv":
        return OPENCV_DISTORTION_LENGTHS
    return (0, ROS_DISTORTION_MODELS[model])


def _check_pinhole(where: str, key: str, K: np.ndarray, width: int, height: int) -> None:
    """Raise unless ``K`` is ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` with focal lengths in
    range and the principal point in the ``width x height`` image."""
    low = 1e-3 * max(width, height)  # a field of view below 180 degrees
    if not (low <= K[0, 0] <= MAX_FOCAL_PX and low <= K[1, 1] <= MAX_FOCAL_PX):
        raise InputError(
            f"{where}{key}: expected focal lengths fx, fy in [{low:g}, "
            f"{MAX_FOCAL_PX:g}] px, got fx={K[0, 0]:g}, fy={K[1, 1]:g}"
        )
    if K[0, 1] != 0 or np.any(K[2] != (0.0, 0.0, 1.0)) or K[1, 0] != 0:
        raise InputError(
            f"{where}{key}: expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] "
            f"(no skew), got {K.round(6).tolist()}"
        )
    if not (-0.5 <= K[0, 2] <= width - 0.5 and -0.5 <= K[1, 2] <= height - 0.5):
        raise InputError(
            f"{where}{key}: expected the principal point (cx, cy) inside the "
            f"{width}x{height} image, got ({K[0, 2]:g}, {K[1, 2]:g})"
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
        representable(value, key)  # an integer beyond a float's range, a LongInteger token
        a = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError, InputError):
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


def _read_ros(path: Path | str, data: object, stream: str = "raw") -> Calibration:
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

    def optional(key: str, n: int, shape: tuple[int, int]) -> np.ndarray | None:
        return None if data.get(key) is None else matrix(key, n).reshape(shape)

    K = matrix("camera_matrix", 9).reshape(3, 3)
    d = np.zeros(0)
    model = data.get("distortion_model", "plumb_bob")
    if model == "" and not (data.get("distortion_coefficients") or {}).get("data"):
        model = "plumb_bob"  # a driver's uncalibrated camera_info: no model, no numbers
    if not isinstance(model, str) or model not in ROS_DISTORTION_MODELS:
        raise _fail(path, "distortion_model", f"one of {list(ROS_DISTORTION_MODELS)}", model)
    if data.get("distortion_coefficients") is not None:
        d = matrix("distortion_coefficients", (0, ROS_DISTORTION_MODELS[model]))
    w = _size(path, "image_width", data["image_width"])
    h = _size(path, "image_height", data["image_height"])
    binning = tuple(
        _count(path, key, data.get(key, 0), MAX_BINNING) or 1 for key in ("binning_x", "binning_y")
    )
    roi, rectify = (0, 0, 0, 0), False
    if data.get("roi") is not None:
        r = data["roi"]
        if not isinstance(r, dict):
            raise _fail(path, "roi", "a mapping (x_offset, y_offset, width, height)", r)
        keys = ("x_offset", "y_offset", "width", "height")
        roi = tuple(_count(path, f"roi.{k}", r.get(k, 0), MAX_IMAGE_SIDE) for k in keys)
        rectify = r.get("do_rectify", False)
        if not isinstance(rectify, bool):
            raise _fail(path, "roi.do_rectify", "true or false", rectify)
    name = data.get("camera_name", "camera")
    if not isinstance(name, str):
        raise _fail(path, "camera_name", "a string", name)
    return Calibration(
        K,
        d,
        w,
        h,
        str(path),
        model,
        optional("rectification_matrix", 9, (3, 3)),
        optional("projection_matrix", 12, (3, 4)),
        binning,  # type: ignore[arg-type]
        roi,  # type: ignore[arg-type]
        rectify,
        stream,
        name,
    )


def _count(path: Path | str, key: str, value: object, top: int) -> int:
    """A non-negative integer of at most ``top`` (a float with an integer value accepted)."""
    if isinstance(value, float) and value.is_integer() and abs(value) <= top:
        value = int(value)
    if not _is_int(value) or not 0 <= value <= top:  # type: ignore[operator]
        raise _fail(path, key, f"an integer in 0..{top}", value)
    return int(value)  # type: ignore[arg-type]


def from_camera_info(msg: object, source: str = "camera_info", stream: str = "raw") -> Calibration:
    """The calibration of a ``sensor_msgs/msg/CameraInfo`` message (ROS 2 field names: ``k``,
    ``d``, ``r``, ``p``, ``width``, ``height``, ``distortion_model``, ``binning_x``,
    ``binning_y``, ``roi``), checked like a ``camera_info`` file (keys named as there).

    Args:
        msg: The message (any object with those attributes, e.g. a ``rosbags`` message).
        source: How to name it in error messages (e.g. ``bag.mcap:/camera/camera_info``).
        stream: ``"raw"`` or ``"rectified"`` (:attr:`Calibration.stream`).

    Raises:
        InputError: as :func:`load_calibration`.
    """
    roi = getattr(msg, "roi", None)
    data: dict[str, object] = {
        "image_width": getattr(msg, "width", None),
        "image_height": getattr(msg, "height", None),
        "camera_matrix": {"data": _as_list(getattr(msg, "k", None))},
        "distortion_model": getattr(msg, "distortion_model", ""),
        "distortion_coefficients": {"data": _as_list(getattr(msg, "d", None))},
        "rectification_matrix": {"data": _as_list(getattr(msg, "r", None))},
        "projection_matrix": {"data": _as_list(getattr(msg, "p", None))},
        "binning_x": getattr(msg, "binning_x", 0),
        "binning_y": getattr(msg, "binning_y", 0),
    }
    if roi is not None:
        keys = ("x_offset", "y_offset", "width", "height", "do_rectify")
        data["roi"] = {k: getattr(roi, k, 0) for k in keys}
    return _read_ros(source, data, stream)


def _as_list(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def camera_info(cal: Calibration) -> dict[str, object]:
    """The fields of the ``sensor_msgs/msg/CameraInfo`` message of ``cal`` (no header):
    ``height``, ``width``, ``distortion_model``, ``d``, ``k``, ``r``, ``p``, ``binning_x``,
    ``binning_y`` and ``roi`` (a dict of ``x_offset``, ``y_offset``, ``height``, ``width``,
    ``do_rectify``), as :func:`write_ros` writes them.

    An ``"opencv"`` model is written as ``plumb_bob`` (up to 5 coefficients, padded with
    zeros) or ``rational_polynomial`` (up to 8).

    Raises:
        InputError: more than 8 coefficients (ROS has no such model).
    """
    n = len(cal.distortion)
    d = [float(x) for x in cal.distortion]
    model = cal.model
    if model == "opencv":
        if n > 8:
            raise InputError(f"distortion: expected at most 8 coefficients for ROS, got {n}")
        d += [0.0] * ((5 if n <= 5 else 8) - n)
        model = "plumb_bob" if len(d) == 5 else "rational_polynomial"
    x, y, w, h = cal.roi
    return {
        "height": cal.height,
        "width": cal.width,
        "distortion_model": model,
        "d": d,
        "k": [float(v) for v in cal.camera_matrix.ravel()],
        "r": [float(v) for v in cal.rectification.ravel()],  # type: ignore[union-attr]
        "p": [float(v) for v in cal.projection.ravel()],  # type: ignore[union-attr]
        "binning_x": cal.binning[0],
        "binning_y": cal.binning[1],
        "roi": {
            "x_offset": x,
            "y_offset": y,
            "height": h,
            "width": w,
            "do_rectify": bool(cal.roi_rectify),
        },
    }


def load_calibration(path: str | Path, stream: str = "raw") -> Calibration:
    """Read an OpenCV (YAML/XML) or ROS ``camera_info`` (YAML) calibration file.

    ``stream`` says which images the calibration is used for: ``"raw"``, or
    ``"rectified"`` (a ROS ``image_rect`` topic: the camera ``P``), see
    :attr:`Calibration.stream`.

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
            cal = _read_opencv(path, text)
            return cal if stream == "raw" else cal.with_stream(stream)
        except InputError:
            raise
        except Exception as exc:  # cv2.error: a syntax error in the file
            raise InputError(
                f"{path}: expected a valid OpenCV FileStorage file, got {_cv_reason(exc)}"
            ) from None
    return _read_ros(path, load_yaml(text, str(path)), stream)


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
    cal = cal.image_camera()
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
    """Write ``cal`` as OpenCV ``FileStorage`` YAML or XML (by the file's extension), into a
    new file renamed onto ``path`` (a link at ``path`` is replaced, not written through).

    OpenCV's files have no binning, region or stream: the images' calibration
    (:meth:`Calibration.image_camera`) is written.

    Raises:
        InputError: an ``equidistant`` model (OpenCV's files do not name the model;
            :func:`write_ros` keeps it).
    """
    import cv2

    cal = cal.image_camera()
    if cal.model == "equidistant":
        raise InputError(
            "distortion_model: expected a model an OpenCV file can hold (plumb_bob, "
            "rational_polynomial), got 'equidistant' (write a ROS camera_info instead)"
        )
    with replacing(path) as tmp:  # OpenCV writes by name: a file of ours, never a link
        fs = cv2.FileStorage(str(tmp), cv2.FILE_STORAGE_WRITE)
        fs.write("image_width", cal.width)
        fs.write("image_height", cal.height)
        fs.write("camera_matrix", np.array(cal.camera_matrix))
        d = cal.distortion if len(cal.distortion) else np.zeros(5)  # no empty matrix in OpenCV
        fs.write("distortion_coefficients", np.array(d).reshape(-1, 1))
        fs.release()


def write_ros(path: str | Path, cal: Calibration, name: str | None = None) -> None:
    """Write ``cal`` as ROS ``camera_info`` YAML, as ``camera_calibration`` writes it
    (:func:`camera_info`'s numbers; ``binning_x``, ``binning_y`` and ``roi`` only when they
    are not the defaults), into a new file renamed onto ``path`` (a link at ``path`` is
    replaced, not written through). :func:`load_calibration` reads back the same calibration
    (every field but :attr:`Calibration.stream`, which is not a file's)."""
    import yaml

    info = camera_info(cal)
    d = info["d"]
    data: dict[str, object] = {
        "image_width": cal.width,
        "image_height": cal.height,
        "camera_name": cal.name if name is None else name,
        "camera_matrix": {"rows": 3, "cols": 3, "data": info["k"]},
        "distortion_model": info["distortion_model"],
        "distortion_coefficients": {"rows": 1, "cols": len(d), "data": d},  # type: ignore[arg-type]
        "rectification_matrix": {"rows": 3, "cols": 3, "data": info["r"]},
        "projection_matrix": {"rows": 3, "cols": 4, "data": info["p"]},
    }
    if cal.binning != (1, 1):
        data["binning_x"], data["binning_y"] = cal.binning
    if any(cal.roi) or cal.roi_rectify:
        data["roi"] = info["roi"]
    with replacing(path) as tmp:  # created here, never through a link
        tmp.write_text(yaml.safe_dump(data, sort_keys=False))
