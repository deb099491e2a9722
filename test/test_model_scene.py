"""Scene loader: shipped values, and clean one-line errors naming the key (DESIGN.md conventions)."""

from __future__ import annotations

import copy
import dataclasses
import math
import re

import numpy as np
import pytest
import yaml

from dual_grasp.errors import ConfigError
from dual_grasp.model.scene import PARAMS, ROBOT_PARAMS, Scene, load_scene, scene_from_dict
from dual_grasp.resources import config_path


@pytest.fixture(scope="module")
def raw() -> dict:
    with open(config_path("scene.yaml"), encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def test_shipped_scene_matches_design() -> None:
    s = load_scene()
    assert s.mass == 2.022
    np.testing.assert_allclose(np.diag(s.inertia), [0.01142, 0.01565, 0.00925], atol=5e-6)
    assert s.width == pytest.approx(0.122)
    assert s.mu == pytest.approx(math.tan(math.radians(28)), abs=1e-4)
    assert s.mu_star == pytest.approx(0.4785, abs=1e-4)
    assert s.mu_t_star == pytest.approx(2 / 3 * 0.4785 * 0.05, abs=1e-5)
    assert s.friction_model == "limit_surface"
    np.testing.assert_array_equal(s.R_bl, [[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    np.testing.assert_allclose(s.r_BE("left"), [0.03, -0.061, 0.0])
    np.testing.assert_allclose(s.r_BE("right"), [0.03, 0.061, 0.0])
    np.testing.assert_allclose(s.R_bE("left")[:, 2], [0, 1, 0])   # left palm pushes along +y_b
    np.testing.assert_allclose(s.R_bE("right")[:, 2], [0, -1, 0])
    np.testing.assert_allclose(s.left.base[:3, 3], [0, -0.75, 0])
    np.testing.assert_allclose(s.right.base[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    np.testing.assert_allclose(s.left.tool[:3, 3], [0, 0, 0.02])
    np.testing.assert_allclose(s.qd_max, 1.05)
    assert (s.fp_min, s.fp_max, s.k1, s.k2) == (5.0, 50.0, 10.0, 0.01)
    assert set(s.plan_params()) >= {"mass", "inertia", "mu_star", "R_bl", "friction_model", "qd_max", "u_max"}


def test_scene_is_immutable() -> None:
    s = load_scene()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mass = 3.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        s.inertia[0, 0] = 1.0


def test_with_overrides_revalidates() -> None:
    s = load_scene()
    assert s.with_overrides(mass=3.0).mass == 3.0
    assert s.with_overrides(palm_thickness=0.03).right.tool[2, 3] == pytest.approx(0.03)
    with pytest.raises(ConfigError, match=r"^box\.mass: "):
        s.with_overrides(mass=-1.0)
    with pytest.raises(ConfigError, match=r"friction\.model"):
        s.with_overrides(friction_model="coulomb")


def _set(d: dict, dotted: str, value: object) -> dict:
    d = copy.deepcopy(d)
    *head, last = dotted.split(".")
    node = d
    for k in head:
        node = node[k]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value
    return d


_DELETE = object()


@pytest.mark.parametrize(("key", "value", "field"), [
    ("box.mass", _DELETE, "box.mass"),                       # missing key
    ("box.mass", "heavy", "box.mass"),                       # wrong type
    ("box.mass", float("nan"), "box.mass"),                  # NaN
    ("box.mass", 0.0, "box.mass"),                           # non-physical
    ("box.colour", "brown", "box.colour"),                   # unknown key
    ("friction.mu", -0.1, "friction.mu"),
    ("friction.mu", True, "friction.mu"),                    # bool is not a number
    ("contact.radius", 0.0, "contact.radius"),
    ("box.com_offset", [0.08, 0.0], "box.com_offset"),       # disc leaves the 0.2 m face
    ("limits.fp_min", 60.0, "limits.fp_min"),                # fp_min >= fp_max
    ("limits.qd_max", [1.05] * 5, "limits.qd_max"),          # wrong length
    ("limits.qd_max", [3.0] * 6, "limits.qd_max"),           # above hardware limits
    ("contact.R_bl", [[1, 0, 0], [0, 1, 0], [0, 0, 2]], "contact.R_bl"),
    ("box.inertia", [[1, 0, 0], [0, -1, 0], [0, 0, 1]], "box.inertia"),
    ("robots.left.rotation", [[1, 0, 0], [0, 1, 0], [0, 0, -1]], "robots.left.rotation"),
    ("robots.right.home_q", [0.0] * 3, "robots.right.home_q"),
    ("gravity", float("inf"), "gravity"),
    ("friction.model", "coulomb", "friction.model"),
])
def test_loader_errors_name_the_key(raw: dict, key: str, value: object, field: str) -> None:
    with pytest.raises(ConfigError) as err:
        scene_from_dict(_set(raw, key, value))
    assert err.value.field == field
    assert "\n" not in str(err.value)


def test_load_scene_file_errors(tmp_path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_scene(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("box: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_scene(bad)


def test_round_trip_through_file(raw: dict, tmp_path) -> None:
    f = tmp_path / "scene.yaml"
    f.write_text(yaml.safe_dump(_set(raw, "box.mass", 3.5)))
    s = load_scene(f)
    assert isinstance(s, Scene) and s.mass == 3.5 and s.source == str(f)


def _outside(p) -> list[float]:
    """Values just outside the declared range of ``p`` (one per bound)."""
    return [v for v in (p.gt, None if p.ge is None else p.ge - 1.0, None if p.le is None else p.le + 0.5)
            if v is not None]


_RANGED = [(name, v) for name, p in PARAMS.items() for v in _outside(p)]


@pytest.mark.parametrize(("name", "bad"), _RANGED, ids=[f"{n}={v}" for n, v in _RANGED])
def test_every_declared_range_is_enforced_by_the_loader(raw: dict, name: str, bad: float) -> None:
    p = PARAMS[name]
    *head, leaf = p.key.split(".")
    node = raw
    for k in head:
        node = node[k]
    value = copy.deepcopy(node[leaf])
    if isinstance(value, list):
        value[0] = bad
    else:
        value = bad
    with pytest.raises(ConfigError) as err:
        scene_from_dict(_set(raw, p.key, value))
    assert err.value.field == p.key
    assert f"must be {p.range_text()}" in str(err.value)


def _commented_keys() -> dict[str, str]:
    """Dotted key → its end-of-line comment in the shipped config/scene.yaml."""
    out, stack = {}, []
    for line in config_path("scene.yaml").read_text(encoding="utf-8").splitlines():
        m = re.match(r"^( *)(\w+):[^#]*(?:#\s*(.*))?$", line)
        if not m:
            continue
        depth = len(m.group(1)) // 2
        stack[depth:] = [m.group(2)]
        if m.group(3):
            out[".".join(stack)] = m.group(3)
    return out


def test_scene_yaml_comments_state_the_declared_units() -> None:
    comments = _commented_keys()
    declared = {p.key: p.unit for p in PARAMS.values()}
    declared |= {f"robots.{side}.{p.key}": p.unit for side in ("left", "right") for p in ROBOT_PARAMS}
    for key, unit in declared.items():
        if unit:
            assert re.match(rf"{re.escape(unit)}([ ,(]|$)", comments[key]), (key, unit, comments[key])


def test_missing_key_names_what_and_unit(raw: dict) -> None:
    with pytest.raises(ConfigError, match=r"^box\.mass: missing key; add it \(m_b.*, kg; config/scene\.yaml"):
        scene_from_dict(_set(raw, "box.mass", _DELETE))
    with pytest.raises(ConfigError, match=r"^robots\.left\.home_q: missing key; add it \(.*, rad; "):
        scene_from_dict(_set(raw, "robots.left.home_q", _DELETE))


def test_bad_overrides_and_sides_are_config_errors() -> None:
    s = load_scene()
    with pytest.raises(ConfigError, match=r"^box\.mass: must be a number"):
        s.with_overrides(mass="heavy")
    with pytest.raises(ConfigError, match=r"^box\.size: expected shape \(3,\)"):
        s.with_overrides(box_size=[0.2, 0.1])
    with pytest.raises(ConfigError, match=r"^friction\.safety_factor: must be in \(0, 1\], got 1\.5"):
        s.with_overrides(safety_factor=1.5)
    with pytest.raises(ConfigError, match=r"^side: "):
        s.robot("middle")
    with pytest.raises(ConfigError, match=r"^robots\.left\.base: "):
        dataclasses.replace(s.left, base=np.eye(3))
