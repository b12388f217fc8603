"""The visibility guard (legvs.control.visibility): its geometry, when it acts, a loss it saves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from legvs.camera.intrinsics import Intrinsics
from legvs.control.visibility import FeatureIndex, VisibilityGuard
from legvs.errors import InputError
from legvs.runs.build import prepare
from legvs.runs.execute import simulate
from legvs.runs.sweep import Job
from legvs.runs.sweep_batch import eligible
from legvs.scenario.spec import load

ROOT = Path(__file__).resolve().parents[2]
CAM = Intrinsics(320.0, 320.0, 320.0, 240.0, 640, 480)
IDX = FeatureIndex(0, 1, 2, 3)
S_STAR = np.array([0.0, 0.0, 0.5, 0.0])


def test_fit_factor_of_a_quarter_turn_is_the_frame_over_the_radius():
    # two points at +-r on x about the principal point, a quarter turn left: the sweep
    # reaches |x| = r (start) and |y| = r (end), so f = min(hx, hy) / r with the margin
    r, margin = 0.5, 20.0
    s = np.array([0.0, 0.0, 0.5, -np.pi / 2])  # error -pi/2: turn by +pi/2
    xy = np.array([[-r, 0.0], [r, 0.0]])
    f = VisibilityGuard(margin).fit_factor(s, S_STAR, s - S_STAR, xy, IDX, CAM)
    hx, hy = (320.0 - margin) / 320.0, (240.0 - margin) / 320.0
    assert f == pytest.approx(min(hx, hy) / r, rel=1e-12)


def test_the_sweep_follows_the_centroid_to_the_goal():
    # no rotation left; the centroid (xn / an) goes from the centre to the goal's, near the
    # right border: the fit is set by the goal end of the line
    s_star = np.array([0.45, 0.0, 0.5, 0.0])  # goal centroid x = 0.9
    s = np.array([0.0, 0.0, 0.5, 0.0])
    xy = np.array([[-0.05, 0.0], [0.05, 0.0]])
    f = VisibilityGuard(0.0).fit_factor(s, s_star, s - s_star, xy, IDX, CAM)
    assert f == pytest.approx(1.0 / 0.95, rel=1e-12)


def test_the_error_is_untouched_where_the_sweep_fits():
    guard = VisibilityGuard(20.0)
    rng = np.random.default_rng(5)
    for _ in range(20):
        xy = rng.uniform(-0.2, 0.2, (4, 2))
        s = np.r_[rng.uniform(-0.05, 0.05, 2), 0.5, rng.uniform(-np.pi, np.pi)]
        e = s - S_STAR
        assert np.array_equal(guard.error(s, S_STAR, e, xy, IDX, CAM), e)


def test_a_sweep_out_of_the_frame_moves_the_camera_back():
    guard = VisibilityGuard(20.0, backoff=3.0)
    s = np.array([0.0, 0.0, 0.5, 1.5])
    xy = np.array([[-0.7, 0.0], [0.7, 0.0]])
    e = s - S_STAR
    f = guard.fit_factor(s, S_STAR, e, xy, IDX, CAM)
    assert 0 < f < 1
    out = guard.error(s, S_STAR, e, xy, IDX, CAM)
    assert out[2] == pytest.approx(0.5 - 0.5 / f**3, rel=1e-12)
    assert np.array_equal(np.delete(out, 2), np.delete(e, 2))  # only an's error changes
    # closer than an* f^3 (an's own error already moves the camera back farther): untouched
    near = s.copy()
    near[2] = 0.99 * 0.5 * f**3
    assert np.array_equal(guard.error(near, S_STAR, near - S_STAR, xy, IDX, CAM), near - S_STAR)


def test_bad_settings_name_their_keys():
    with pytest.raises(InputError, match=r"control\.visibility_margin"):
        VisibilityGuard(-1.0)
    with pytest.raises(InputError, match=r"control\.visibility_backoff"):
        VisibilityGuard(10.0, backoff=0.5)
    with pytest.raises(InputError, match="xn, yn, an"):
        FeatureIndex.of(("a", "b"), (False, True))


def _quad(extra: list[str]):
    # a start of box B of studies/basin_report.py (turned 80 deg about the optical axis,
    # image near the border) from which the plain law loses the quadrilateral
    return load(
        ROOT / "scenarios" / "sim_quad.yaml",
        [
            "noise.pixel_sigma=0",
            "control.max_iterations=1500",
            "start.translation=[0.085, 0.098, -0.232]",
            "start.rpy_deg=[-10.7, 9.2, 80.5]",
            "features.set=legendre-redundant",
            "output.plots=false",
            *extra,
        ],
    )


@pytest.mark.slow
def test_the_guard_keeps_the_target_in_view_where_the_plain_law_loses_it():
    plain = simulate(prepare(_quad([])))
    guarded = simulate(prepare(_quad(["control.visibility_margin=20"])))
    assert plain.status == "target_lost"
    assert guarded.status == "converged"
    assert guarded.translation_error[-1] < 1e-3


def test_guarded_cells_run_in_the_single_run_loop():
    sc = _quad(["control.visibility_margin=20"])
    assert not eligible(Job(sc, 0, 0, "legendre-redundant", 0.0, (0.0,) * 3, (0.0,) * 3))
    assert eligible(Job(_quad([]), 0, 0, "legendre-redundant", 0.0, (0.0,) * 3, (0.0,) * 3))


@pytest.mark.parametrize("name", ["sim_quad.yaml", "sim_square.yaml"])
def test_runs_that_keep_clear_of_the_border_are_bit_identical(name):
    runs = [
        simulate(prepare(load(ROOT / "scenarios" / name, ["output.plots=false", *extra])))
        for extra in ([], ["control.visibility_margin=20"])
    ]
    assert runs[0].status == runs[1].status == "converged"
    assert np.array_equal(runs[0].v_c, runs[1].v_c)
    assert np.array_equal(runs[0].T_wc, runs[1].T_wc)


def test_a_margin_the_goal_image_does_not_keep_is_refused(tmp_path, capsys):
    from legvs.cli import main as cli

    path = tmp_path / "quad.yaml"
    path.write_text((ROOT / "scenarios" / "sim_quad.yaml").read_text())
    # the quadrilateral's goal image comes within about 48 px of the border
    assert cli.main(["validate", str(path), "--set", "control.visibility_margin=20"]) == 0
    capsys.readouterr()
    assert cli.main(["validate", str(path), "--set", "control.visibility_margin=100"]) == 2
    err = capsys.readouterr().err
    assert "control.visibility_margin: expected a margin the goal image keeps" in err
    assert "got 100" in err and err.count("\n") == 1
