"""The four shipped paths (config/paths): shape as DESIGN.md asks, reachable by both arms continuously."""

from __future__ import annotations

import numpy as np
import pytest

from dual_grasp.model.grasp import contact_forces, friction_ratio, static_fp_min
from dual_grasp.model.kinematics import Arm, track_ik
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import available_motions, motion_path
from dual_grasp.model.scene import Scene

MOTIONS = ["3d1", "3d2", "6d1", "6d2"]



def test_all_four_are_shipped() -> None:
    assert set(MOTIONS) <= set(available_motions())


@pytest.mark.parametrize("name", MOTIONS)
def test_path_shape(name: str) -> None:
    p = motion_path(name)
    assert p.name == name and p.degree == 4 and 6 <= p.position_control_points.shape[0] <= 10
    count = p.position_control_points.shape[0]
    np.testing.assert_allclose(p.knots[4:count + 1], np.linspace(0, 1, count - 3))   # clamped uniform
    assert 0.8 <= p.length() <= 1.5
    s = np.linspace(0, 1, 501)
    theta = p.theta(s)
    np.testing.assert_allclose(theta[0], 0.0)
    rot_deg = np.degrees(np.abs(theta).max())
    if name.startswith("3d"):
        assert rot_deg == 0.0
    else:
        assert 20 <= rot_deg <= 45
        np.testing.assert_allclose(theta[-1], 0.0)
        assert np.degrees(np.abs(theta[:, 2]).max()) < 10     # keep wrists away from q5 = 0


@pytest.mark.parametrize("name", MOTIONS)
@pytest.mark.parametrize("side", ["left", "right"])
def test_reachable_continuously_by_home_branch(scene: Scene, name: str, side: str) -> None:
    p = motion_path(name)
    s = np.linspace(0, 1, 1001)
    T = palm_motion(scene, side, p.motion(s, 0.0, 0.0)).T
    arm = Arm.from_setup(scene.robot(side))
    q = track_ik(arm, T, scene.robot(side).home_q, s, side, min_manipulability=0.05, max_step=0.05)
    assert np.max(np.abs(q[0] - scene.robot(side).home_q)) < 0.3      # starts on the home branch
    assert np.abs(q).max() < 2 * np.pi                                  # inside UR10e joint limits


@pytest.mark.parametrize("name", MOTIONS)
def test_start_pose_holds_at_the_static_minimum(scene: Scene, name: str) -> None:
    m = motion_path(name).motion(np.zeros(1), 0.0, 0.0)
    fp = static_fp_min(scene, scene.friction_model, m.theta[0])
    assert fp == pytest.approx(static_fp_min(scene), rel=1e-9)        # θ(0) = 0: gravity tangential
    assert friction_ratio(contact_forces(scene, m, fp), scene).max() == pytest.approx(1.0)
