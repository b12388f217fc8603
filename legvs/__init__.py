"""legvs: image-moment visual servoing with Legendre and geometric moments."""

from legvs.errors import DegenerateError, InputError, LegvsError

__version__ = "0.1.0"

__all__ = ["DegenerateError", "InputError", "LegvsError", "Servo", "__version__"]


def __getattr__(name: str) -> object:
    """``legvs.Servo`` (:mod:`legvs.servo`), imported on first use (it loads OpenCV)."""
    if name == "Servo":
        from legvs.servo import Servo

        return Servo
    raise AttributeError(f"module 'legvs' has no attribute {name!r}")
