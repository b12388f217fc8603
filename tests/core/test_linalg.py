"""The least-squares solve and the condition numbers, against numpy's LAPACK results."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from legvs.core.geometry import pose_error, pose_errors
from legvs.core.linalg import condition_numbers, damped_solve


@pytest.mark.parametrize("shape", [(6, 6), (9, 6), (6, 4)])
@pytest.mark.parametrize("mu", [0.0, 0.05])
def test_damped_solve_matches_the_normal_equations(shape, mu, rng):
    A, b = rng.normal(size=shape), rng.normal(size=shape[0])
    x = damped_solve(A, b, mu)
    ref = np.linalg.solve(A.T @ A + mu**2 * np.eye(shape[1]), A.T @ b)
    assert np.allclose(x, ref, rtol=1e-10, atol=1e-12)


def test_rank_deficient_system_falls_back_to_the_pseudo_inverse(rng):
    A, b = rng.normal(size=(6, 6)), rng.normal(size=6)
    A[:, 2] = 0.0
    assert np.allclose(damped_solve(A, b), np.linalg.pinv(A, rcond=1e-6) @ b, atol=1e-12)
    assert np.all(np.isfinite(damped_solve(A, b, 0.1)))  # damping makes it regular


def test_condition_numbers_of_a_stack(rng):
    S = rng.normal(size=(5, 6, 6))
    assert np.allclose(condition_numbers(S), np.linalg.cond(S), rtol=1e-12)
    assert condition_numbers(S[0]).shape == ()
    assert condition_numbers(np.zeros((0, 6, 6))).shape == (0,)
    assert condition_numbers(np.zeros((6, 6))) == np.inf


def test_batched_pose_errors_match_the_rotation_angle(rng):
    T_star = pin.exp6(pin.Motion(rng.normal(size=6)))  # seeded (SE3.Random is not)
    poses = [T_star * pin.exp6(pin.Motion(rng.normal(size=6) * 0.3)) for _ in range(8)]
    et, er = pose_errors(np.array([T.homogeneous for T in poses]), T_star)
    for T, t_err, r_err in zip(poses, et, er, strict=True):
        dR = T_star.rotation.T @ T.rotation
        assert r_err == pytest.approx(np.degrees(np.linalg.norm(pin.log3(dR))), abs=1e-6)
        assert t_err == pytest.approx(np.linalg.norm(T.translation - T_star.translation))
        assert pose_error(T, T_star) == pytest.approx((t_err, r_err))
