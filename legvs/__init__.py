"""legvs: image-moment visual servoing with Legendre and geometric moments."""

from legvs.errors import DegenerateError, InputError, LegvsError

__version__ = "0.1.0"

__all__ = ["DegenerateError", "InputError", "LegvsError", "__version__"]
