"""Gains file: every gain of config/admittance.yaml, left out, of the wrong type or out of range, is a
ConfigError naming the key as the YAML file writes it and saying what to write instead."""

from __future__ import annotations

import dataclasses

import pytest
import yaml

from dual_grasp.control.gains import GAINS, AdmittanceGains, gains_from_dict, load_gains
from dual_grasp.errors import ConfigError
from dual_grasp.resources import config_path

# the YAML keys as a user writes them, and for each a value below its range
KEYS = {
    "translational.M": [200.0, 0.0, 50.0],
    "translational.D": [2400.0, 2400.0, -1.0],
    "translational.K": [-500.0, 500.0, 100.0],
    "rotational.M": [15.0, 15.0, 0.0],
    "rotational.D": [-1.0, 1200.0, 1200.0],
    "rotational.K": [400.0, -0.1, 400.0],
    "pose_feedback": 0.0,
    "presqueeze_time": -3.0,
    "squeeze_ramp_time": 0.0,
    "release_time": -1.0,
    "stale_timeout": 0.0,
    "start_tolerance": [0.005, -0.05],
    "slip_ratio": 0.0,
    "detect_time": -0.05,
    "crush_margin": 0.0,
    "ft_cutoff": 0.0,
    "tool_mass": -0.1,
    "halt_time": -0.3,
    "partner_timeout": 0.0,
    "handback_delay": -0.01,
    "tare_tolerance": 0.0,
    "rest_limit": -1.0,
    "sign_force": 0.0,
}
VECTORS = {k for k, v in KEYS.items() if isinstance(v, list)}


def _shipped() -> dict:
    return yaml.safe_load(config_path("admittance.yaml").read_text())


def _set(d: dict, key: str, value) -> None:
    part, _, sub = key.rpartition(".")
    (d[part] if part else d)[sub] = value


def _pop(d: dict, key: str) -> None:
    part, _, sub = key.rpartition(".")
    del (d[part] if part else d)[sub]


def _error(d: dict) -> str:
    with pytest.raises(ConfigError) as exc:
        gains_from_dict(d)
    return str(exc.value)


def test_every_key_of_the_yaml_file_is_declared_once():
    assert [g.key for g in GAINS] == list(KEYS)
    assert len({g.attr for g in GAINS}) == len(GAINS)
    assert {g.attr for g in GAINS} == {f.name for f in dataclasses.fields(AdmittanceGains)}


def test_declared_defaults_are_the_shipped_file():
    d = _shipped()
    for g in GAINS:
        part, _, sub = g.key.rpartition(".")
        written = (d[part] if part else d)[sub]
        assert (list(g.default) if isinstance(g.default, tuple) else g.default) == written, g.key


@pytest.mark.parametrize("key", list(KEYS))
def test_missing_gain_is_named(key):
    d = _shipped()
    _pop(d, key)
    msg = _error(d)
    assert msg.startswith(f"{key}: missing key") and "shipped value" in msg


@pytest.mark.parametrize("key", list(KEYS))
@pytest.mark.parametrize("bad", ["20", True, None, "list"])
def test_gain_of_the_wrong_type_is_named(key, bad):
    d = _shipped()
    if bad == "list":
        bad = 1.0 if key in VECTORS else [1.0]  # a number where a list belongs, and the reverse
    _set(d, key, bad)
    msg = _error(d)
    assert msg.startswith(f"{key}: got {bad!r}; must be "), msg
    assert ("list of" in msg) == (key in VECTORS)


@pytest.mark.parametrize("key", list(KEYS))
def test_gain_out_of_range_is_named_with_its_range(key):
    d = _shipped()
    _set(d, key, KEYS[key])
    msg = _error(d)
    assert msg.startswith(f"{key}: got "), msg
    assert "> 0" in msg or ">= 0" in msg


@pytest.mark.parametrize("key", sorted(VECTORS))
def test_vector_gain_of_the_wrong_length_or_non_finite_is_named(key):
    d = _shipped()
    _set(d, key, [1.0] * 4)
    assert _error(d).startswith(f"{key}: got ")
    _set(d, key, [1.0, float("nan"), 1.0][: 2 if key == "start_tolerance" else 3])
    assert _error(d).startswith(f"{key}: got ")


def test_damping_and_stiffness_may_be_zero_masses_may_not():
    d = _shipped()
    d["translational"]["K"] = [0.0, 0.0, 0.0]
    d["rotational"]["D"] = [0.0, 0.0, 0.0]
    g = gains_from_dict(d)
    assert list(g.K_t) == [0.0, 0.0, 0.0] and list(g.D_r) == [0.0, 0.0, 0.0]
    d["rotational"]["M"] = [0.0, 15.0, 15.0]
    assert _error(d).startswith("rotational.M: ")


def test_unknown_keys_are_named_with_what_is_allowed():
    d = _shipped()
    d["pose_gain"] = 20.0
    assert _error(d).startswith("pose_gain: unknown key; allowed: translational, rotational, pose_feedback")
    d = _shipped()
    d["rotational"]["B"] = [1.0, 1.0, 1.0]
    assert _error(d) == "rotational.B: unknown key; allowed in rotational: M, D, K"
    d = _shipped()
    d["translational"] = [1.0]
    assert _error(d).startswith("translational: missing or not a mapping")
    assert _error([1, 2]).startswith("<root>: ")


def test_squeeze_ramp_longer_than_the_presqueeze_is_named():
    d = _shipped()
    d["squeeze_ramp_time"] = 4.0
    assert _error(d).startswith("squeeze_ramp_time: must not exceed presqueeze_time = 3.0 s")


def test_replace_checks_too_and_names_the_yaml_key():
    gains = load_gains()
    with pytest.raises(ConfigError, match=r"^pose_feedback: got -1\.0"):
        dataclasses.replace(gains, k_pose=-1.0)
    with pytest.raises(ConfigError, match=r"^translational\.D: "):
        dataclasses.replace(gains, D_t=[1.0, 2.0])
    fast = dataclasses.replace(gains, k_pose=1e4)
    assert fast.k_pose == 1e4 and list(fast.M_t) == [200.0, 200.0, 50.0]


def test_stored_types():
    g = load_gains()
    assert type(g.k_pose) is float and g.start_tolerance == (0.005, 0.05)
    assert g.M_t.shape == (3,) and not g.M_t.flags.writeable
    assert AdmittanceGains().K_r.tolist() == [400.0, 400.0, 400.0]
