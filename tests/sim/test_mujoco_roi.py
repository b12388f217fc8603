"""A dense target tracked in a region of interest: the same pixels, the same moments."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from legvs.errors import TargetLost
from legvs.targets import desired_pose, offset_pose

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def pair():
    """Two backends of ``scenarios/region.yaml`` (2x supersampled): tracked and full-frame."""
    from legvs.sim.gl import use_gl

    use_gl()
    from legvs.runs import build
    from legvs.scenario import spec as scenario

    exp = build.prepare(scenario.load(ROOT / "scenarios" / "region.yaml"), "region.yaml")
    order = exp.features.moment_order()
    tracked, full = exp.plan.build(order), exp.plan.build(order)
    tracked.roi, full.roi = True, False
    yield tracked, full
    tracked.close()
    full.close()


def place(sims, shift: float) -> None:
    """Put each arm where the pentagon, seen from 0.5 m, has moved by ``(shift, shift / 2)`` m
    and turned by ``10 shift`` deg (without resetting the tracked region)."""
    sim = sims[0]
    tg = sim.target.target
    T_oc = offset_pose(tg, desired_pose(tg, 0.5), (shift, 0.5 * shift, 0.0), (0, 0, 10 * shift))
    q = sim.arm.inverse_kinematics(sim.target.T_wo * T_oc)
    for s in sims:
        s.data.qpos[s.scene.qpos_adr] = q
        mujoco.mj_forward(s.scene.model, s.data)


def moments_or_lost(sim):
    try:
        return sim.observe(noisy=False).moments.m
    except TargetLost:
        return None


# Measured: at most 1 grey level on 0 to 1.3e-4 of the pixels (the projection's float32
# rounding); the bound leaves a margin of about 8x.
@pytest.mark.parametrize(
    "window", [(0, 0, 640, 480), (100, 60, 420, 300), (1, 2, 639, 477), (517, 401, 640, 480)]
)
def test_a_window_renders_the_full_frames_crop(pair, window):
    sim = pair[0]
    place(pair, 0.05)
    full = sim.render().astype(int)
    u0, v0, u1, v1 = window
    k = sim.camera.supersample
    part = sim.render(window=window)
    assert part.shape == (k * (v1 - v0), k * (u1 - u0), 3)
    diff = np.abs(part - full[k * v0 : k * v1, k * u0 : k * u1])
    assert diff.max() <= 1 and (diff > 0).mean() < 1e-3


def test_tracked_moments_equal_the_full_frames_until_both_lose_the_target(pair):
    tracked, full = pair
    tracked.reset(tracked.q)
    first = tracked.full_frames
    worst, lost = 0.0, 0
    for shift in np.linspace(0.0, 0.45, 31):  # the target moves out through the image corner
        place(pair, shift)
        m, m_ref = moments_or_lost(tracked), moments_or_lost(full)
        assert (m is None) == (m_ref is None), shift
        if m is None:
            lost += 1
            continue
        worst = max(worst, float(np.abs(m - m_ref).max() / np.abs(m_ref).max()))
    # measured: 1e-6 of the largest moment (the windows' rounding-level pixel differences)
    assert worst < 1e-5 and lost >= 3
    # one full frame to start, then tracked; each lost frame re-renders in full
    assert tracked.full_frames - first == 1 + lost


def test_a_target_leaving_the_region_is_found_in_a_full_frame(pair):
    tracked, full = pair
    place(pair, 0.0)
    tracked.reset(tracked.q)
    n = tracked.full_frames
    tracked.observe(noisy=False)
    tracked.observe(noisy=False)  # tracked: the region around the centred target
    full.observe(noisy=False)
    assert tracked.full_frames == n + 1
    assert np.array_equal(tracked.last_frame, full.last_frame)  # videos get the full view
    place(pair, 0.3)  # one jump, far beyond the region's margin
    m, m_ref = moments_or_lost(tracked), moments_or_lost(full)
    assert tracked.full_frames == n + 2
    assert np.abs(m - m_ref).max() <= 1e-5 * np.abs(m_ref).max()
