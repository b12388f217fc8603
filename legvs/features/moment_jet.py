"""The raw moments as jets: each ``m_pq`` carried with its interaction matrix ``L_m``.

Every feature is a function of the raw moments; :func:`moment_jet` seeds the table of jets
``(m_pq, L_m_pq)`` from which the moment transforms (:mod:`legvs.moments.transforms`,
:func:`legvs.moments.legendre.legendre_transform`) and the feature formulas derive every
other quantity together with its exact interaction matrix.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from legvs.core.jet import Workspace, table
from legvs.core.kernel import inline_kernel, kernel
from legvs.moments.geometric import Moments
from legvs.moments.interaction import interaction_row


@inline_kernel
def seed(
    m: np.ndarray, dense: bool, plane: np.ndarray, order: int = -1, ws: Workspace | None = None
) -> np.ndarray:
    """Jets ``(m_pq, L_m_pq)`` of order ``order`` (``< n``, default ``n - 1``) from an
    order-``n`` table: ``(order + 1, order + 1, 7)``.

    A set whose formulas read moments up to order ``k`` seeds ``order = k``: the transforms
    keep the total order, so the higher rows would be computed and never read. ``ws``: an
    optional :func:`~legvs.core.jet.workspace` the table is taken from.
    """
    n1 = order + 1 if order >= 0 else m.shape[0] - 1
    return _seed(m, dense, plane, table(ws, n1, 7))


@kernel
def _seed(m: np.ndarray, dense: bool, plane: np.ndarray, out: np.ndarray) -> np.ndarray:
    """:func:`seed` into the zero table ``out`` (plain arrays: see
    :func:`legvs.moments.transforms._about`).

    ``plane`` is ``(A, B, C)``, or ``(A, B, C)`` followed by the moments' own interaction
    matrices, the ``(n + 1, n + 1, 6)`` table of ``m`` flattened (weighted photometric
    moments, :class:`legvs.moments.photometric.PhotometricMoments`), which are then used
    instead of those of plain regions or point sets.
    """
    n1 = out.shape[0]
    N1 = m.shape[0]
    A, B, C = plane[0], plane[1], plane[2]
    given = plane.shape[0] > 3
    for p in range(n1):
        for q in range(n1 - p):
            out[p, q, 0] = m[p, q]
            if given:
                k = 3 + 6 * (p * N1 + q)
                out[p, q, 1:] = plane[k : k + 6]
            else:
                interaction_row(m, dense, A, B, C, p, q, out[p, q, 1:])
    return out


def moment_jet(moments: Moments, plane: npt.ArrayLike) -> np.ndarray:
    """Raw moments of order ``<= n - 1`` with their interaction matrices.

    Args:
        moments: Table of order ``n``.
        plane: ``(A, B, C)`` [1/m].

    Returns:
        ``(n, n, 7)`` jets: ``[p, q, 0] = m_pq`` and ``[p, q, 1:] = L_m_pq``.
    """
    return seed(
        np.ascontiguousarray(moments.m, dtype=float), moments.dense, seed_plane(moments, plane)
    )


def seed_plane(moments: Moments, plane: npt.ArrayLike, size: int | None = None) -> np.ndarray:
    """The ``plane`` argument of :func:`seed` for ``moments``: ``(A, B, C)``, followed by the
    moments' own interaction matrices when they carry them (weighted photometric moments),
    of the table's first ``size`` rows and columns (default: all)."""
    abc = np.asarray(plane, dtype=float).reshape(3)
    interaction = getattr(moments, "interaction", None)
    if interaction is None:
        return abc
    L = interaction(abc)
    n1 = L.shape[0] if size is None else size
    return np.concatenate([abc, np.ascontiguousarray(L[:n1, :n1]).ravel()])
