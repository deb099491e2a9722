"""The uncertainty set: the YAML section, its validation, its members' scenes and their held motion."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from dual_grasp.errors import ConfigError
from dual_grasp.model import grasp
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import scene_from_dict
from dual_grasp.model.uncertainty import Member, UncertaintySet, com_shift, held_motion, member_scene
from dual_grasp.resources import config_path, read_yaml


@pytest.fixture(scope="module")
def scene_dict() -> dict:
    return read_yaml(config_path("scene.yaml"), "scene")


def _with(scene_dict: dict, section) -> dict:
    d = copy.deepcopy(scene_dict)
    d["uncertainty"] = section
    return d


def test_shipped_set_is_the_documented_one(scene):
    u = scene.uncertainty
    assert u.mass == (1.8, 2.2) and u.e_x == (0.02, 0.04) and u.e_y == (-0.01, 0.01)
    assert u.mu == (0.48, 0.5317) and u.tracking_error == 0.05


def test_missing_keys_are_the_scene_values(scene_dict):
    s = scene_from_dict(_with(scene_dict, {"mass": [1.9, 2.1]}))
    u = s.uncertainty
    assert u.e_x == (s.e_x, s.e_x) and u.mu == (s.mu, s.mu) and u.tracking_error == 0.0
    assert len(u.corners()) == 2 and len(u.binding_corners()) == 1


def test_no_section_means_no_set(scene_dict):
    d = copy.deepcopy(scene_dict)
    d.pop("uncertainty", None)
    assert scene_from_dict(d).uncertainty is None
    assert scene_from_dict(_with(scene_dict, None)).uncertainty is None


@pytest.mark.parametrize(("section", "key"), [
    ({"mass": [2.2, 1.8]}, "uncertainty.mass"),  # inverted
    ({"mass": []}, "uncertainty.mass"),  # empty
    ({"mass": [0.0, 2.0]}, "uncertainty.mass"),
    ({"mu": [-0.1, 0.5]}, "uncertainty.mu"),
    ({"mu": [0.5, 0.4]}, "uncertainty.mu"),
    ({"e_x": [0.02, 0.09]}, "uncertainty.e_x"),  # the disc leaves the face
    ({"tracking_error": 0.9}, "uncertainty.tracking_error"),
    ({"tracking_error": "5 %"}, "uncertainty.tracking_error"),
    ({"mass_range": [1, 2]}, "uncertainty.mass_range"),
    ([1, 2], "uncertainty"),
])  # fmt: skip
def test_bad_sets_name_the_key(scene_dict, section, key):
    with pytest.raises(ConfigError) as exc:
        scene_from_dict(_with(scene_dict, section))
    assert exc.value.field == key
    assert "\n" not in str(exc.value)


def test_corners_and_binding_corners(scene):
    u = scene.uncertainty
    corners = u.corners()
    assert len(corners) == 32 and len({tuple(m.to_dict().values()) for m in corners}) == 32
    binding = u.binding_corners()
    assert len(binding) == 4
    assert all(m.mass == 2.2 and m.mu == 0.48 and m.squeeze == pytest.approx(0.95) for m in binding)


def test_sample_is_seeded_and_inside(scene):
    u = scene.uncertainty
    a, b, c = u.sample(50, seed=3), u.sample(50, seed=3), u.sample(50, seed=4)
    assert a == b and a != c
    for m in a:
        assert u.mass[0] <= m.mass <= u.mass[1] and u.e_y[0] <= m.e_y <= u.e_y[1]
        assert abs(m.squeeze - 1) <= u.tracking_error


def test_set_round_trips_through_its_dict(scene):
    assert UncertaintySet.from_dict(scene.uncertainty.to_dict()) == scene.uncertainty


def test_member_scene_scales_inertia_and_keeps_the_rest(scene):
    m = member_scene(scene, Member(2.2, 0.04, -0.01, 0.48))
    assert m.mass == 2.2 and m.e_x == 0.04 and m.e_y == -0.01 and m.mu == 0.48
    assert m.mu_star == pytest.approx(scene.safety_factor * 0.48)
    np.testing.assert_allclose(m.inertia, scene.inertia * 2.2 / scene.mass)
    assert m.uncertainty is None and m.fp_max == scene.fp_max and m.width == scene.width


def test_held_motion_keeps_the_palm_contact_points(scene):
    """The member's COM moves so that B + R·r_BE(member) = the nominal contact point, at every s."""
    path = motion_path("6d1")
    s = np.linspace(0, 1, 41)
    motion = path.motion(s, np.full_like(s, 0.4), np.full_like(s, 0.2))
    member = member_scene(scene, Member(2.0, 0.04, 0.01, 0.5))
    held = held_motion(scene, member, motion)
    for side in ("left", "right"):
        np.testing.assert_allclose(held.r + held.R @ member.r_BE(side), motion.r + motion.R @ scene.r_BE(side),
                                   atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(com_shift(scene, member), [-0.01, 0.0, 0.01], atol=1e-15)
    # its acceleration is the second derivative of that position: central differences in s at constant ṡ
    sd, h = 0.4, 1e-4
    mid = np.array([0.3, 0.6])
    pos = [held_motion(scene, member, path.motion(mid + k * h, np.full(2, sd), np.zeros(2))).r for k in (-1, 0, 1)]
    rdd_fd = (pos[0] - 2 * pos[1] + pos[2]) / h**2 * sd**2
    np.testing.assert_allclose(held_motion(scene, member, path.motion(mid, np.full(2, sd), np.zeros(2))).rdd,
                               rdd_fd, atol=1e-4)  # fmt: skip
    # a heavier box pushes harder on the palms: the contact forces scale with the mass at the same COM
    f1 = grasp.contact_forces(member_scene(scene, Member(2.0, scene.e_x, scene.e_y, 0.5)), motion, 0.0)
    f2 = grasp.contact_forces(member_scene(scene, Member(4.0, scene.e_x, scene.e_y, 0.5)), motion, 0.0)
    np.testing.assert_allclose(f2.f_left, 2 * f1.f_left, rtol=1e-12, atol=1e-12)
