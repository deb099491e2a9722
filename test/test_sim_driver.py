"""The UR10e driver model (dual_grasp.sim.driver), element by element against its parameters.

Every figure is measured back from what the model outputs (readings, stamps, applied velocities),
not recomputed with the model's formula: σ as a sample standard deviation, the acceleration limit as the
time a step command takes, the latency as where the first response starts, the lag as the slope of a
log-response, and so on. The model is pure numpy, so no simulator and no ROS are involved.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from dual_grasp.errors import ConfigError
from dual_grasp.sim.driver import PARAMS, PROFILES, DriverArm, FidelityProfile, fidelity_profile, node_overrides

QD_HW = np.array([2.094, 2.094, 3.14, 3.14, 3.14, 3.14])
DT = 0.002
TOOL_MASS = 0.3  # kg, palm disc 0.1 + pad 0.2 (SimParams)
TOOL_COM = np.array([0.0, 0.0, -0.005])
G = np.array([0.0, 0.0, -9.81])
EYE = np.eye(3)


def arm(name: str = "ur10e", seed: int = 0, side: str = "left", **over: float) -> DriverArm:
    return DriverArm(fidelity_profile(name, seed, **over), side, QD_HW, TOOL_MASS, TOOL_COM, G, DT)


def sensor_only(seed: int = 0, **over: float) -> DriverArm:
    """An ideal arm with only the given sensor elements on, so each can be measured alone."""
    return arm("ideal", seed, **over)


def readings(a: DriverArm, n: int, w: np.ndarray | None = None, R: np.ndarray = EYE, t0: float = 0.0) -> np.ndarray:
    w = np.zeros(6) if w is None else w
    return np.array([a.wrench_reading(t0 + k * DT, w, R) for k in range(n)])


def run(a: DriverArm, qd_of_t, duration: float, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Step the command path for ``duration`` s from ``t0``: command qd_of_t(t) (None = no new command)
    at each step start t.

    Returns the step end times (n,) and the applied velocities (n, 6)."""
    n = int(round(duration / DT))
    t = t0 + DT * np.arange(n)
    out = np.empty((n, 6))
    for k, tk in enumerate(t):
        qd = qd_of_t(tk)
        if qd is not None:
            a.cmd(tk, qd)
        out[k] = a.applied_qd(tk, DT)
    return t + DT, out


# ------------------------------------------------------------------------------------ profile and params
def test_params_table_is_the_profile():
    names = [f.name for f in fields(FidelityProfile)][2:]
    assert [p.name for p in PARAMS] == names
    ur, ideal = fidelity_profile("ur10e", 3), fidelity_profile("ideal", 3)
    for p in PARAMS:
        assert getattr(ur, p.name) == p.default and getattr(ideal, p.name) == p.ideal
        assert p.unit and p.source and p.doc and p.low <= p.high
        assert p.low <= p.default <= p.high, p.name
    assert PROFILES == ("ur10e", "ideal")


def test_ideal_turns_every_error_off():
    p = fidelity_profile("ideal", 0)
    zero = ("clock_phase_max", "clock_jitter", "stamp_gap", "stamp_gap_spread", "ft_noise_force", "ft_noise_torque",
            "ft_bias_force", "ft_bias_torque", "ft_drift_force", "ft_drift_torque", "ft_scale_error", "payload_error",
            "zero_residual_force", "zero_residual_torque", "cmd_latency", "cmd_lag")
    off = ("ft_range_force", "ft_range_torque", "cmd_accel", "tcp_force_limit", "joint_speed_factor")
    assert all(getattr(p, n) == 0.0 for n in zero) and all(getattr(p, n) == math.inf for n in off)
    assert p.speed_scaling == 1.0


def test_the_issue_defaults():
    p = fidelity_profile()
    assert (p.name, p.seed) == ("ur10e", 0)
    assert (p.ft_noise_force, p.ft_noise_torque, p.ft_bias_force, p.ft_bias_torque) == (1.0, 0.03, 5.5, 0.5)
    assert (p.ft_range_force, p.ft_range_torque, p.ft_scale_error, p.payload_error) == (100.0, 10.0, 0.02, 0.1)
    assert (p.cmd_accel, p.cmd_latency, p.cmd_lag, p.stop_time, p.tcp_force_limit) == (40.0, 0.004, 0.01, 0.3, 150.0)
    assert (p.clock_phase_max, p.clock_jitter, p.stamp_gap, p.stamp_gap_spread) == (0.002, 20e-6, 30e-6, 10e-6)


def _bad_values(p) -> list[object]:
    bad: list[object] = [p.low - max(1.0, abs(p.low)), p.high * 2 + 1, math.nan, "1", True, None]
    if p.ideal != math.inf:
        bad.append(math.inf)
    return bad


@pytest.mark.parametrize("param", PARAMS, ids=lambda p: p.name)
def test_bad_value_of_every_parameter_names_it(param):
    for name in PROFILES:
        for v in _bad_values(param):
            with pytest.raises(ConfigError) as e:
                fidelity_profile(name, 0, **{param.name: v})
            assert e.value.field == param.name and param.name in str(e.value)
            assert "\n" not in str(e.value)


def test_bad_profile_seed_and_names():
    with pytest.raises(ConfigError, match="^fidelity: must be ur10e | ideal"):
        fidelity_profile("ur5e", 0)
    for seed in (-1, 1.5, "3", True):
        with pytest.raises(ConfigError, match="^seed: "):
            fidelity_profile("ur10e", seed)
    with pytest.raises(ConfigError, match="^ft_noise: is not a fidelity parameter"):
        fidelity_profile("ur10e", 0, ft_noise=1.0)
    with pytest.raises(ConfigError, match="^cmd_latency: must be 0 ... 0.5 s, got 1"):
        fidelity_profile("ur10e", 0, cmd_latency=1.0)
    with pytest.raises(ConfigError, match="^ft_noise_force: .* got -0.1"):
        fidelity_profile("ur10e", 0, ft_noise_force=-0.1)
    with pytest.raises(ConfigError, match="^stamp_gap_spread: must be below stamp_gap"):
        fidelity_profile("ur10e", 0, stamp_gap=10e-6, stamp_gap_spread=10e-6)
    fidelity_profile("ur10e", 0, stamp_gap=0.0, stamp_gap_spread=0.0)  # both off is fine
    with pytest.raises(ConfigError, match="^side: "):
        DriverArm(fidelity_profile(), "middle", QD_HW, TOOL_MASS)
    with pytest.raises(ConfigError, match="^limits.qd_hw_max: "):
        DriverArm(fidelity_profile(), "left", QD_HW[:3], TOOL_MASS)
    with pytest.raises(ConfigError, match="^tool_mass: "):
        DriverArm(fidelity_profile(), "left", QD_HW, -1.0)


def test_node_overrides_keep_ideal_ideal():
    values = {p.name: p.default for p in PARAMS}
    assert node_overrides(values) == {}
    values["ft_noise_force"] = 0.5
    over = node_overrides(values)
    assert over == {"ft_noise_force": 0.5}
    p = fidelity_profile("ideal", 0, **over)
    assert p.ft_noise_force == 0.5 and p.ft_bias_force == 0.0 and p.cmd_accel == math.inf


# ------------------------------------------------------------------------------------------- F/T sensor
def test_noise_sigma_measured_back():
    a = sensor_only(1, ft_noise_force=1.0, ft_noise_torque=0.03)
    r = readings(a, 20_000, np.array([10.0, -5.0, 30.0, 0.1, 0.2, -0.3]))
    sd = r.std(axis=0)
    assert np.allclose(sd[:3], 1.0, rtol=0.1) and np.allclose(sd[3:], 0.03, rtol=0.1)
    # white: no correlation between successive readings
    e = r[:, 2] - r[:, 2].mean()
    assert abs(e[1:] @ e[:-1] / (e @ e)) < 0.05


def test_noise_sigma_on_the_full_profile():
    a = arm("ur10e", 2, ft_drift_force=0.0, ft_drift_torque=0.0)
    sd = readings(a, 20_000).std(axis=0)
    assert np.allclose(sd[:3], 1.0, rtol=0.1) and np.allclose(sd[3:], 0.03, rtol=0.1)


def test_bias_measured_back_is_uniform_within_the_accuracy():
    # one bias per run and axis: measured as the mean of a recording at no load, over many runs
    est = np.array([readings(arm("ur10e", s, ft_drift_force=0.0, ft_drift_torque=0.0, payload_error=0.0), 200)
                    .mean(axis=0) for s in range(300)])
    f, t = est[:, :3].ravel(), est[:, 3:].ravel()
    assert np.abs(f).max() <= 5.5 + 0.3 and np.abs(t).max() <= 0.5 + 0.01
    assert np.abs(f).max() > 5.2 and np.abs(t).max() > 0.47  # it reaches the accuracy figure
    # uniform in ±a has σ = a/√3
    assert f.std() == pytest.approx(5.5 / math.sqrt(3), rel=0.1)
    assert t.std() == pytest.approx(0.5 / math.sqrt(3), rel=0.1)
    # one recording of 20 000 readings gives its arm's bias back
    a = arm("ur10e", 7, ft_drift_force=0.0, ft_drift_torque=0.0, payload_error=0.0)
    m = readings(a, 20_000).mean(axis=0)
    assert np.allclose(m, a.bias, atol=4 * np.repeat([1.0, 0.03], 3) / math.sqrt(20_000))


def test_drift_grows_like_sqrt_t():
    times = np.array([1.0, 4.0, 16.0, 64.0])
    d = np.empty((400, len(times), 6))
    for s in range(400):
        a = sensor_only(s, ft_drift_force=0.05, ft_drift_torque=0.002)
        a.wrench_reading(0.0, np.zeros(6), EYE)
        d[s] = [a.wrench_reading(t, np.zeros(6), EYE) for t in times]
    sd = d.std(axis=0)  # (times, 6)
    for i, t in enumerate(times):
        assert np.allclose(sd[i, :3], 0.05 * math.sqrt(t), rtol=0.1), (t, sd[i])
        assert np.allclose(sd[i, 3:], 0.002 * math.sqrt(t), rtol=0.1), (t, sd[i])
    # a walk read every 2 ms drifts as much as one read sparsely
    dense = np.array([readings(sensor_only(s, ft_drift_force=0.05), 501)[-1, :3] for s in range(200)])
    assert dense.std() == pytest.approx(0.05 * math.sqrt(1.0), rel=0.1)


def test_scale_error_within_two_percent():
    w = np.array([40.0, -40.0, 60.0, 4.0, -4.0, 6.0])
    gains = np.array([sensor_only(s, ft_scale_error=0.02).wrench_reading(0.0, w, EYE) / w for s in range(300)])
    err = gains - 1.0
    assert np.abs(err).max() <= 0.02 and np.abs(err).max() > 0.019
    assert err.std() == pytest.approx(0.02 / math.sqrt(3), rel=0.1)
    assert np.ptp(err[0]) > 0  # per axis, not one gain for all


def test_saturation_at_the_range():
    a = arm("ur10e", 0)
    for sign in (1.0, -1.0):
        r = readings(a, 2000, sign * np.array([500.0, 300.0, 150.0, 50.0, 20.0, 12.0]))
        assert np.all(np.abs(r[:, :3]) <= 100.0) and np.all(np.abs(r[:, 3:]) <= 10.0)
        assert np.allclose(np.abs(r).max(axis=0), [100.0] * 3 + [10.0] * 3)
    # inside the range nothing is clipped
    r = readings(a, 2000, np.array([50.0, 0, 0, 0, 0, 0]))
    assert r[:, 0].max() < 100.0


def test_payload_error_follows_the_palm_orientation():
    a = sensor_only(0, payload_error=0.1)
    rng = np.random.default_rng(5)
    for _ in range(20):
        q, _r = np.linalg.qr(rng.normal(size=(3, 3)))
        R = q * np.sign(np.linalg.det(q))
        r = a.wrench_reading(0.0, np.zeros(6), R)
        f0 = R @ r[:3]  # the force left in the reading, seen in F_0
        # the configured payload is 10 % too heavy: 0.1·m·g too much is subtracted -> it pushes up in F_0
        assert np.allclose(f0, [0.0, 0.0, 0.1 * TOOL_MASS * 9.81], atol=1e-12)
        assert np.allclose(r[3:], np.cross(TOOL_COM, r[:3]), atol=1e-15)  # its moment about the TCP
    assert np.allclose(arm("ur10e", 0).profile.payload_error * TOOL_MASS * 9.81, 0.2943)


def test_zero_ftsensor_leaves_only_the_residual():
    worst = np.zeros(6)
    load = np.array([3.0, -2.0, -30.0, 0.2, -0.1, 0.05])
    for s in range(100):
        a = arm("ur10e", s, ft_noise_force=0.0, ft_noise_torque=0.0)
        readings(a, 100, load)  # bias, drift, payload error and 30 N of squeeze on the sensor
        assert a.zero_ftsensor()
        left = np.abs(a.wrench_reading(100 * DT, load, EYE))
        assert np.all(left[:3] <= 0.3 + 1e-3) and np.all(left[3:] <= 0.01 + 1e-4)  # + 2 ms of drift
        worst = np.maximum(worst, left)
    assert np.all(worst[:3] > 0.25) and np.all(worst[3:] > 0.008)  # a residual, not a perfect zero
    # with noise on, the mean of a recording after zeroing is the residual
    a = arm("ur10e", 1, ft_drift_force=0.0, ft_drift_torque=0.0)
    readings(a, 10, load)
    a.zero_ftsensor()
    m = readings(a, 20_000, load).mean(axis=0)
    assert np.all(np.abs(m[:3]) <= 0.3 + 0.03) and np.all(np.abs(m[3:]) <= 0.01 + 0.001)


def test_tare_fail_leaves_the_bias():
    p = fidelity_profile("ur10e", 4, ft_drift_force=0.0, ft_drift_torque=0.0, payload_error=0.0)
    a = DriverArm(p, "left", QD_HW, TOOL_MASS, tare_fail=True)
    before = readings(a, 5000).mean(axis=0)
    assert a.zero_ftsensor() is False
    after = readings(a, 5000, t0=10.0).mean(axis=0)
    assert np.allclose(after, before, atol=0.1) and np.abs(after[:3]).max() > 1.0
    assert np.allclose(after, a.bias, atol=0.1)


def test_sign_fault_flips_the_reading():
    p = fidelity_profile("ideal", 0)
    a = DriverArm(p, "right", QD_HW, TOOL_MASS, wrench_sign=-1.0)
    w = np.array([1.0, 2.0, -30.0, 0.1, 0.2, 0.3])
    assert np.array_equal(a.wrench_reading(0.0, w, EYE), -w)


def test_frame_id():
    assert arm("ur10e", side="right").frame_id == "right_tool0_controller"
    assert arm("ideal", side="left").frame_id == "left_palm"


# ------------------------------------------------------------------------------------------------- clocks
def test_stamps_of_two_arms_never_equal_and_the_wrench_comes_later():
    left, right = arm("ur10e", 3, side="left"), arm("ur10e", 3, side="right")
    n = 20_000
    ts = DT * np.arange(1, n + 1)
    L = np.array([left.stamps(k, t) for k, t in enumerate(ts, 1)])
    R = np.array([right.stamps(k, t) for k, t in enumerate(ts, 1)])
    assert not set(L.ravel()) & set(R.ravel())
    assert np.all(L[:, 0] != R[:, 0]) and np.all(L[:, 1] != R[:, 1])
    for S in (L, R):
        gap = S[:, 1] - S[:, 0]
        assert gap.min() >= 20e-6 - 1e-12 and gap.max() <= 40e-6 + 1e-12
        assert gap.mean() == pytest.approx(30e-6, rel=0.02)
        assert np.all(np.diff(S[:, 0]) > 0) and np.all(S[1:, 0] > S[:-1, 1])  # each arm in order
    jitter = L[:, 0] - ts  # the left arm is the reference (phase 0)
    assert jitter.std() == pytest.approx(20e-6, rel=0.1) and abs(jitter.mean()) < 1e-6
    assert np.median(R[:, 0] - ts) == pytest.approx(right.phase, abs=2e-6)
    assert left.stamps(17, 0.034) == left.stamps(17, 0.034)  # a pure function of the cycle


def test_phase_offset_uniform_over_runs():
    phases = np.array([arm("ur10e", s, side="right").phase for s in range(2000)])
    assert phases.min() >= 0.0 and phases.max() < 0.002
    assert phases.mean() == pytest.approx(0.001, rel=0.05)
    assert np.histogram(phases, bins=4, range=(0, 0.002))[0].min() > 400
    assert all(arm("ur10e", s, side="left").phase == 0.0 for s in range(5))


def test_ideal_stamps_are_the_step_time():
    left, right = arm("ideal", 0, side="left"), arm("ideal", 0, side="right")
    for k, t in enumerate([0.002, 0.004000000000000001, 1.234]):
        assert left.stamps(k, t) == right.stamps(k, t) == (t, t)


# ------------------------------------------------------------------------------------------ command path
def test_last_command_is_held_without_timeout():
    a = arm("ur10e", 0)
    v = np.array([0.2, -0.1, 0.3, 0.0, 0.1, -0.2])
    _, out = run(a, lambda t: v if t == 0.0 else None, 3.0)
    assert np.allclose(out[-1000:], v, atol=1e-12)


def test_acceleration_limit_measured_from_a_step():
    a = arm("ur10e", 0, cmd_latency=0.0, cmd_lag=0.0)
    v = np.array([0.4, -0.8, 2.0, 0.04, 0.0, -3.0])
    t, out = run(a, lambda t: v if t == 0.0 else None, 0.2)
    for j in range(6):
        if v[j] == 0:
            assert np.all(out[:, j] == 0)
            continue
        reached = t[np.argmax(np.isclose(out[:, j], v[j], rtol=0, atol=1e-12))]
        assert reached == pytest.approx(abs(v[j]) / 40.0, abs=DT)
        assert np.abs(np.diff(out[:, j])).max() <= 40.0 * DT + 1e-12  # never faster than 40 rad/s²


@pytest.mark.parametrize("latency", [0.004, 0.005])
def test_latency_measured_from_a_step(latency):
    a = arm("ur10e", 0, cmd_latency=latency, cmd_lag=0.0)
    t_cmd = 0.010
    v = np.full(6, 1.0)
    t, out = run(a, lambda t: v if abs(t - t_cmd) < 1e-9 else None, 0.05)
    moving = out[:, 0] > 0
    first = int(np.argmax(moving))
    assert t[first] - DT >= t_cmd + latency - DT - 1e-9  # the first step that moves ends after the latency
    # the 40 rad/s² ramp extrapolated back to zero: where the response starts
    start = t[first + 1] - out[first + 1, 0] / 40.0
    assert start - t_cmd == pytest.approx(latency, abs=1e-9)


def test_velocity_loop_lag_measured_back():
    a = arm("ur10e", 0, cmd_latency=0.0, cmd_accel=math.inf, cmd_lag=0.010)
    t, out = run(a, lambda t: np.full(6, 0.5) if t == 0.0 else None, 0.04)
    # first-order: ln(1 - v/v_c) = -t/τ; fit τ from the slope
    y = np.log(1.0 - out[:, 0] / 0.5)
    slope = np.polyfit(t, y, 1)[0]
    assert -1.0 / slope == pytest.approx(0.010, rel=0.01)
    assert out[np.argmin(np.abs(t - 0.01)), 0] / 0.5 == pytest.approx(1 - math.exp(-1), rel=0.01)


def test_speed_scaling_scales_the_commands():
    a = arm("ideal", 0, speed_scaling=0.5)
    assert a.speed_scaling == 0.5
    _, out = run(a, lambda t: np.full(6, 0.4), 0.01)
    assert np.allclose(out, 0.2)


# ------------------------------------------------------------------------------------ program and stops
def test_protective_stop_at_full_speed_rests_within_stop_time():
    a = arm("ur10e", 0)
    run(a, lambda t: QD_HW if t == 0.0 else None, 0.5)
    assert a.program_running and not a.protective_stopped and a.reason == ""
    a.protective_stop("scheduled fault")
    assert not a.program_running and a.protective_stopped and "scheduled fault" in a.reason
    t, out = run(a, lambda t: QD_HW, 0.5, t0=0.5)  # commands keep coming: ignored
    rest = t[np.argmax(np.all(out == 0, axis=1))] - 0.5
    assert rest <= 0.3 + 1e-9 and rest > 0.3 - DT - 1e-9
    assert np.all(np.diff(np.abs(out), axis=0) <= 1e-12)  # braking, never speeding up
    assert np.all(out[t - 0.5 > 0.3 + 1e-9] == 0)
    assert a.dashboard_play() and a.program_running and not a.protective_stopped
    _, out = run(a, lambda t: np.full(6, 0.1), 0.2, t0=1.0)
    assert np.allclose(out[-1], 0.1)


@pytest.mark.parametrize("how", ["dashboard_stop", "hand_back_control"])
def test_program_stop_brakes_within_stop_time_and_ignores_commands_until_play(how):
    a = arm("ur10e", 0)
    v = np.array([1.0, -1.0, 2.0, 0.5, 0.0, -2.0])
    run(a, lambda t: v if t == 0.0 else None, 0.5)
    assert getattr(a, how)() is True
    assert not a.program_running and not a.protective_stopped and a.reason
    t, out = run(a, lambda t: v, 0.5, t0=0.5)
    assert np.all(out[-10:] == 0) or np.abs(out[-10:]).max() < 1e-9
    # every joint brakes linearly from its velocity to rest within stop_time, as in a protective stop
    at_rest = t[np.argmax(np.abs(out).max(axis=1) < 1e-9)] - 0.5
    assert at_rest == pytest.approx(a.profile.stop_time, abs=2 * DT)
    k = int(round(0.1 / DT))
    np.testing.assert_allclose(out[k], v * (1.0 - (t[k] - 0.5 + DT) / a.profile.stop_time), atol=0.05)
    # play: the old command is not resumed, a new one is followed
    assert a.dashboard_play() and a.program_running
    _, out = run(a, lambda t: None, 0.1, t0=1.0)
    assert np.abs(out).max() < 1e-9
    _, out = run(a, lambda t: v, 0.5, t0=1.1)
    assert np.allclose(out[-1], v)


def test_safety_limits_trigger_a_protective_stop():
    a = arm("ur10e", 0)
    assert not a.check_safety(np.array([0.0, 0.0, 149.0]), np.zeros(6))
    assert a.check_safety(np.array([100.0, 0.0, 120.0]), np.zeros(6))
    assert a.protective_stopped and "TCP force 156.2 N" in a.reason
    b = arm("ur10e", 0)
    assert not b.check_safety(np.zeros(3), QD_HW)
    assert b.check_safety(np.zeros(3), QD_HW * np.array([1, 1, 1.01, 1, 1, 1]))
    assert b.protective_stopped and "joint 3 speed" in b.reason
    c = arm("ideal", 0)
    assert not c.check_safety(np.array([1e4, 0.0, 0.0]), 10 * QD_HW) and c.program_running


def test_ideal_is_an_exact_pass_through():
    a = arm("ideal", 9)
    rng = np.random.default_rng(0)
    for k in range(500):
        t = k * DT
        qd, w = rng.normal(size=6), rng.normal(size=6) * 50
        a.cmd(t, qd)
        assert np.array_equal(a.applied_qd(t, DT), qd)
        assert np.array_equal(a.wrench_reading(t, w, EYE), w)
    assert a.program_running and a.speed_scaling == 1.0


# ------------------------------------------------------------------------------------------- randomness
def _recording(seed: int, side: str = "left", with_stamps: bool = True) -> np.ndarray:
    a = arm("ur10e", seed, side=side)
    rows = []
    for k in range(300):
        t = k * DT
        a.cmd(t, np.full(6, 0.3 * math.sin(10 * t)))
        st = a.stamps(k, t) if with_stamps else ()
        rows.append(np.concatenate([a.applied_qd(t, DT), a.wrench_reading(t, np.full(6, 5.0), EYE)]))
        if k == 150:
            a.zero_ftsensor()
        if with_stamps:
            rows[-1] = np.concatenate([rows[-1], st])
    return np.array(rows)


def test_same_seed_same_output_other_seed_other_output():
    assert np.array_equal(_recording(11), _recording(11))
    assert not np.array_equal(_recording(11)[:, 6:], _recording(12)[:, 6:])
    assert not np.array_equal(_recording(11, "left"), _recording(11, "right"))
    # the readings do not depend on whether the stamps were asked for
    assert np.array_equal(_recording(11)[:, :12], _recording(11, with_stamps=False))


def test_frame_fault_gives_the_pre_3_8_driver_frame_id():
    healthy = DriverArm(fidelity_profile("ur10e", 0), "left", QD_HW, TOOL_MASS)
    wrong = DriverArm(fidelity_profile("ur10e", 0), "left", QD_HW, TOOL_MASS, wrong_frame=True)
    assert healthy.frame_id == "left_tool0_controller" and wrong.frame_id == "left_tool0"


@pytest.mark.parametrize("name", ["ur10e", "ideal"])
def test_a_joint_state_is_the_arms_state_at_its_own_stamp(name: str) -> None:
    """The physics steps both arms together; each driver stamps at its own cycle (the right arm up to 2 ms after
    the left). The published angles are the state at the stamp, as a real arm's measurement is, so that a joint
    moving at constant speed reads q(stamp) exactly; on ``ideal`` the stamp is the step's end and nothing moves."""
    qd = np.array([0.5, -0.3, 0.2, 1.0, -0.8, 0.1])
    for side in ("left", "right"):
        drv = arm(name, side=side)
        for k, t in enumerate((0.002, 0.004, 1.0)):
            q_t = 0.1 + qd * t  # the state at the end of the physics step
            stamp = drv.stamps(k, t)[0]
            got = drv.joint_reading(q_t, qd, stamp - t)
            np.testing.assert_allclose(got, 0.1 + qd * stamp, rtol=0, atol=1e-15)
            if name == "ideal":
                assert stamp == t and np.array_equal(got, q_t)
    right = arm(name, side="right")
    lead = right.stamps(0, 0.002)[0] - 0.002
    assert (0.0 < lead < 0.002 + 1e-4) if name == "ur10e" else lead == 0.0
