"""The closed loop's true box and sensor scale, which a campaign varies: the simulated box may differ from the
scene the controllers use, and both F/T sensors may share a scale error.

Checked against statics, not against the code's own output: a box held still at θ = 0 (gravity tangential)
loads each palm with m·g/2 along the tangent and a torsion ½·e_x·m·g about the normal, with the TRUE mass and
COM offset; sensors reading (1 + k) times the truth make the controllers squeeze f_p/(1 + k).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dual_grasp.app.closed_loop import ClosedLoopResult, hold_plan, run_closed_loop
from dual_grasp.model.scene import SIDES, Scene

F_P = 45.0  # N, enough for the heaviest, most offset box below (37 N with the true μ)


@pytest.fixture(scope="module")
def short_gains(gains):
    return dataclasses.replace(gains, presqueeze_time=1.8, squeeze_ramp_time=1.2)


@pytest.fixture(scope="module")
def plan(scene):
    return hold_plan(scene, np.array([0.6, 0.0, 0.4]), np.zeros(3), F_P, duration=0.2)


def _held_wrench(res: ClosedLoopResult, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Per palm, at the last step: the force along z_0 (N) and the torsion about the contact normal (N m)."""
    normal = res.object_rot[-1] @ scene.R_bl[:, 2]
    cw = res.contact_wrench[-1]
    return cw[:, 2], np.abs(cw[:, 3:] @ normal)


@pytest.mark.parametrize("mass, e_x", [(2.4, 0.045), (1.8, 0.0)])
def test_true_mass_and_com_offset_load_the_palms(scene, short_gains, plan, mass, e_x):
    truth = scene.with_overrides(mass=mass, inertia=scene.inertia * mass / scene.mass, e_x=e_x)
    res = run_closed_loop(plan, scene, short_gains, hold_time=0.3, truth=truth)
    lift, torsion = _held_wrench(res, scene)
    g = scene.g
    np.testing.assert_allclose(lift, [mass * g / 2] * 2, rtol=0.03)
    np.testing.assert_allclose(torsion, [0.5 * e_x * mass * g] * 2, atol=0.02)
    assert res.metrics["slip_mm"] < 1.0 and res.metrics["aborted"] == 0.0


def test_without_truth_the_scene_is_the_box(scene, short_gains, plan):
    lift, torsion = _held_wrench(run_closed_loop(plan, scene, short_gains, hold_time=0.3), scene)
    np.testing.assert_allclose(lift, [scene.mass * scene.g / 2] * 2, rtol=0.03)
    np.testing.assert_allclose(torsion, [0.5 * scene.e_x * scene.mass * scene.g] * 2, atol=0.02)


def test_common_sensor_scale_error_changes_the_true_squeeze(scene, short_gains, plan):
    k = 0.10
    res = run_closed_loop(plan, scene, short_gains, hold_time=0.3, ft_scale=k)
    for side in SIDES:  # the sensors read (1 + k) times the truth, the controllers make the reading f_p
        assert res.metrics[f"eps_med_{side}"] == pytest.approx(100.0 * (1.0 / (1.0 + k) - 1.0), abs=1.5)
        assert res.metrics[f"eps_ft_med_{side}"] == pytest.approx(0.0, abs=1.5)
