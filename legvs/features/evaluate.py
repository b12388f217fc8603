"""One-call evaluation of a feature set at a current and a desired observation.

This is the engine of ``legvs features --json`` and the place where a near-singular ``L*``
is detected and reported (a warning naming the features and the condition number).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from legvs.core.linalg import condition_numbers
from legvs.features.base import FeatureSet, FeatureValue

if TYPE_CHECKING:
    from legvs.targets import Target

#: ``L*`` with a condition number above this is reported as near-singular.
CONDITION_LIMIT = 1e6


class SingularInteractionWarning(UserWarning):
    """``L*`` is rank deficient or badly conditioned."""


@dataclass(frozen=True)
class Evaluation:
    """Features at the current and desired observations.

    Attributes:
        current: Features and ``L`` at the current observation.
        desired: Features and ``L*`` at the desired observation.
        error: ``s - s*`` (angles wrapped).
        warnings: Human-readable diagnostics (e.g. a singular ``L*``).
    """

    current: FeatureValue
    desired: FeatureValue
    error: np.ndarray
    warnings: tuple[str, ...]


def conditioning(fv: FeatureValue, label: str = "L*") -> str | None:
    """A warning text when ``fv.L`` is near-singular, naming the features involved.

    The features named are those with a large component in the left singular vector of the
    smallest singular value of the row-normalized ``L`` (so that rows of very different
    scales compare): the combination of features that the camera motion cannot move
    independently.
    """
    cond = float(condition_numbers(fv.L))
    if cond <= CONDITION_LIMIT:
        return None
    norms = np.linalg.norm(fv.L, axis=1, keepdims=True)
    U, _, _ = np.linalg.svd(fv.L / np.where(norms > 0, norms, 1.0))
    u = np.abs(U[:, -1])
    names = [n for n, w in zip(fv.names, u, strict=True) if w > 0.3 * u.max()]
    return (
        f"{label} is near-singular (condition number {cond:.3g} > {CONDITION_LIMIT:.0e}): "
        f"features {names} are (nearly) uncontrollable at the desired pose"
    )


def evaluate_pair(
    features: FeatureSet,
    target: Target,
    xy: npt.ArrayLike,
    plane: npt.ArrayLike,
    xy_star: npt.ArrayLike,
    plane_star: npt.ArrayLike,
    z_star: float,
) -> Evaluation:
    """Bind ``features`` at the desired observation and evaluate both observations.

    ``target`` gives the moments of its points' images (:meth:`legvs.targets.Target.moments`):
    ``xy`` now, ``xy_star`` at the desired pose.

    Emits :class:`SingularInteractionWarning` (and lists it in the result) when ``L*`` is
    near-singular.
    """
    order = features.moment_order()
    m_star = target.moments(xy_star, order)
    bound = features.bind(m_star, z_star)
    desired = bound.evaluate(m_star, plane_star)
    current = bound.evaluate(target.moments(xy, order), plane)
    notes = []
    msg = conditioning(desired)
    if msg is not None:
        notes.append(f"{features.name}: {msg}")
        warnings.warn(notes[-1], SingularInteractionWarning, stacklevel=2)
    return Evaluation(current, desired, current.error(desired.s), tuple(notes))
