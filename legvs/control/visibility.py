"""A visibility guard for the servo law: back off before the target's image leaves the frame.

The moment features ``[xn, yn, an, ..., alpha]`` decouple the in-plane rotation from the
depth (``an``): from a start turned far about the optical axis the law turns the image
about the target's centroid at constant size, and a large image near the border sweeps out
of the frame on the way (the losses of ``reports/false-equilibria.md``). The guard predicts the
region the image will sweep: the target's image points ``x_i``, turned about their centroid
``c`` through the rotation ``alpha`` still has to make (``d = -(alpha - alpha*)``), while the
centroid moves on the straight line to the goal's ``c*``::

    p_ij = c_j + R(tau_j d) (x_i - c),   c_j = c + tau_j (c* - c),   tau_j in [0, 1]

Moving the camera back along its optical axis scales the image of a fronto-parallel plane
about the principal point by ``Z / (Z + dZ)``, so the largest factor ``f`` by which the swept
points fit in the frame shrunk by ``margin_px`` says how far back the camera must be for the
sweep to stay in view: at ``an / f`` (``an`` is proportional to the depth). The guard raises
the reference of ``an`` to ``an / f^backoff`` when that is above ``an*``: the error the law
sees becomes ``an - an / f^backoff`` (negative: move back). ``backoff > 1`` reacts before
the image reaches the margin, since the law only follows its reference exponentially.

Where the swept image fits (``f >= 1``: the rotation left is small, or the image is well
inside the frame) the error is untouched, so near a goal whose image keeps the margin the
law is exactly ``v = -lambda L^+ (s - s*)``, and the goal is still the only equilibrium of
``s``. It uses the image only (no pose): it runs on a real camera as in the simulators.

Reference: the failure it addresses is the retreat problem of Chaumette 1998 ("Potential
problems of stability and convergence in image-based and position-based visual
servoing") seen from the other side: moments do not retreat, so the image must be kept in
view by shaping the reference (Mezouar & Chaumette 2002 plan it; this guard reacts).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import expect


@dataclass(frozen=True)
class VisibilityGuard:
    """Raise the reference of ``an`` while the image would sweep out of the frame.

    Attributes:
        margin_px: Distance from the image border the swept image must keep [pixel].
        backoff: Exponent of the fit factor in the raised reference ``an / f^backoff``.
        samples: Points of the sweep ``tau_j`` (the rotation and the centroid's line).
    """

    margin_px: float
    backoff: float = 3.0
    samples: int = 17

    def __post_init__(self) -> None:
        expect(self.margin_px >= 0, "control.visibility_margin", "a margin >= 0 px", self.margin_px)
        expect(self.backoff >= 1, "control.visibility_backoff", "an exponent >= 1", self.backoff)
        expect(self.samples >= 2, "visibility.samples", "an integer >= 2", self.samples)

    def fit_factor(
        self,
        s: np.ndarray,
        s_star: np.ndarray,
        error: np.ndarray,
        xy: np.ndarray,
        index: FeatureIndex,
        intrinsics: Intrinsics,
    ) -> float:
        """Largest scale ``f`` about the principal point at which the swept image fits.

        Args:
            s, s_star, error: ``(k,)`` features, desired features, ``s - s*`` (angles wrapped).
            xy: ``(N, 2)`` normalized image points of the target (points or outline).
            index: Where ``xn, yn, an`` and the orientation are in ``s``.
            intrinsics: The camera (its frame and principal point).
        """
        ix, iy, ia, it = index.xn, index.yn, index.an, index.angle
        c = np.array([s[ix], s[iy]]) / s[ia]  # xn = an xg (Tahri & Chaumette 2005)
        c_star = np.array([s_star[ix], s_star[iy]]) / s_star[ia]
        d = 0.0 if it is None else -float(error[it])
        tau = np.linspace(0.0, 1.0, self.samples)[:, None]
        rel = np.asarray(xy, dtype=float) - c
        cos, sin = np.cos(tau * d), np.sin(tau * d)
        cx = c[0] + tau * (c_star[0] - c[0])
        cy = c[1] + tau * (c_star[1] - c[1])
        px = cx + cos * rel[None, :, 0] - sin * rel[None, :, 1]
        py = cy + sin * rel[None, :, 0] + cos * rel[None, :, 1]
        m, cam = self.margin_px, intrinsics
        fx = _fit(px, (m - cam.u0) / cam.px, (cam.width - m - cam.u0) / cam.px)
        fy = _fit(py, (m - cam.v0) / cam.py, (cam.height - m - cam.v0) / cam.py)
        return min(fx, fy)

    def error(
        self,
        s: npt.ArrayLike,
        s_star: npt.ArrayLike,
        error: npt.ArrayLike,
        xy: npt.ArrayLike,
        index: FeatureIndex,
        intrinsics: Intrinsics,
    ) -> np.ndarray:
        """The error the law sees: ``error`` with ``an - an / f^backoff`` for ``an - an*``
        while the swept image does not fit (``f < 1``) and that reference is above ``an*``.

        Example:
            >>> from legvs.camera.intrinsics import Intrinsics
            >>> cam = Intrinsics(320.0, 320.0, 320.0, 240.0, 640, 480)
            >>> guard = VisibilityGuard(20.0)
            >>> idx = FeatureIndex(0, 1, 2, 3)
            >>> s_star = np.array([0.0, 0.0, 0.5, 0.0])
            >>> s = np.array([0.0, 0.0, 0.5, 1.5])  # turned 1.5 rad from the goal
            >>> big = np.array([[-0.7, 0.0], [0.7, 0.0]])  # wider than the frame is high
            >>> e = guard.error(s, s_star, s - s_star, big, idx, cam)
            >>> bool(e[2] < 0)  # move back while turning
            True
        """
        s, s_star, e = (np.asarray(a, dtype=float) for a in (s, s_star, error))
        f = self.fit_factor(s, s_star, e, np.asarray(xy, dtype=float), index, intrinsics)
        an = s[index.an]
        if not 0 < f < 1 or an / f**self.backoff <= s_star[index.an]:
            return e
        out = e.copy()
        out[index.an] = an - an / f**self.backoff
        return out


@dataclass(frozen=True)
class FeatureIndex:
    """Where the guard's features are in a feature vector (``angle``: None for none)."""

    xn: int
    yn: int
    an: int
    angle: int | None

    @classmethod
    def of(cls, names: Sequence[str], angles: Sequence[bool]) -> FeatureIndex:
        """From a feature set's names and angle flags; needs ``xn, yn, an``."""
        expect(
            all(n in names for n in ("xn", "yn", "an")),
            "control.visibility_margin",
            "a feature set with xn, yn, an",
            tuple(names),
        )
        angle = next((i for i, a in enumerate(angles) if a), None)
        return cls(names.index("xn"), names.index("yn"), names.index("an"), angle)


def _fit(p: np.ndarray, lo: float, hi: float) -> float:
    """Largest ``f > 0`` with ``lo <= f p <= hi`` for every entry (``lo < 0 < hi``)."""
    f = np.inf
    pos, neg = p[p > 0], p[p < 0]
    if pos.size:
        f = min(f, hi / pos.max())
    if neg.size:
        f = min(f, lo / neg.min())
    return float(f) if lo < 0 < hi else 0.0
