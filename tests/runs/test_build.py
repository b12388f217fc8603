"""A scenario becomes a checked experiment: goal and start resolved once, a new start
checked as the first one was."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import TINY

from legvs.errors import InputError
from legvs.runs import build
from legvs.scenario.spec import from_mapping


@pytest.fixture(scope="module")
def exp() -> build.Experiment:
    return build.prepare(from_mapping(TINY, "tiny"), "tiny.yaml")


def test_prepare_places_goal_and_start_in_view(exp):
    assert (exp.name, exp.backend, exp.feature_spec) == ("tiny", "kinematic", "legendre")
    assert exp.T_oc0 is not None
    view = exp.plan.world.camera.intrinsics
    assert exp.target.in_view(view, exp.T_oc_star) and exp.target.in_view(view, exp.T_oc0)
    assert not exp.target.in_view(view, exp.T_oc_star * pin.SE3(np.eye(3), np.array([1.0, 0, 0])))


def test_replan_start_keeps_the_rest_and_refuses_a_start_out_of_view(exp):
    T = exp.T_oc_star * pin.SE3(np.eye(3), np.array([0.01, 0.0, 0.0]))
    moved = build.replan_start(exp, T)
    assert moved.T_oc0 == T and moved.T_oc_star == exp.T_oc_star
    assert (moved.law, moved.config, moved.features) == (exp.law, exp.config, exp.features)
    far = exp.T_oc_star * pin.SE3(np.eye(3), np.array([1.0, 0.0, 0.0]))
    with pytest.raises(InputError, match=r"^start: start: expected a pose with the whole"):
        build.replan_start(exp, far)


def test_an_unreachable_goal_names_the_file():
    sc = from_mapping({**TINY, "desired": {"depth": 0.5, "translation": [2.0, 0.0, 0.0]}}, "t")
    with pytest.raises(InputError, match=r"^tiny.yaml: desired: expected a pose"):
        build.prepare(sc, "tiny.yaml")
