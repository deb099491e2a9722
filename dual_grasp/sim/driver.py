"""A UR10e under Universal_Robots_ROS2_Driver (Jazzy), as the fake hardware sees it: pure numpy.

Two pieces (docs/fidelity.md has the table of every parameter with its source):

- :class:`FidelityProfile` (built by :func:`fidelity_profile`): the numbers of every way in which a real
  arm behind the driver differs from the idealised simulator: its own 500 Hz clock (phase, jitter,
  one ``now()`` per broadcaster), the wrist F/T sensor (noise, start-up bias, drift, scale error,
  saturation, payload compensation with a wrong payload, ``zero_ftsensor``), the command path
  (held last command, ``speedj`` acceleration limit, latency, velocity-loop lag), the robot program
  state and the protective stop. ``ideal`` turns every error off, so the simulator's behaviour is
  reproduced exactly. :data:`PARAMS` is the flat table (name, default, unit, range, source) that
  node parameters are generated from.
- :class:`DriverArm`: one arm's driver + robot under a profile, with its own random streams seeded
  from (seed, side) only.

The F/T reading model (TCP axes, about the TCP, environment on the tool, as the simulator's)::

    reading = sign · (clip((1 + s) ⊙ (w_true + Δw_payload) + b + d(t) + n, ±range) − z),
    n ~ N(0, σ²) per axis

with s the per-axis scale error, Δw_payload the weight the wrong configured payload leaves in the
reading (−payload_error·m_tool·g in TCP axes, and its moment about the TCP), b the start-up bias, d the
random-walk drift, z the offset removed by the last successful ``zero_ftsensor`` (the clean reading at
that moment, noise-free, minus a small residual) and sign −1 under a ``sign`` fault.

The command path per joint: a command received at t becomes the target at t + ``cmd_latency``
(the last one is held, no timeout); the ``speedj`` setpoint moves toward the target at no more than
``cmd_accel``; the joint velocity follows the setpoint through a first-order lag ``cmd_lag``. That
velocity is what the physics gets for the step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from dual_grasp.errors import ConfigError
from dual_grasp.model.scene import SIDES

__all__ = ["PARAM", "PARAMS", "PROFILES", "DriverArm", "FidelityProfile", "ProfileParam", "fidelity_profile",
           "node_overrides", "wrench_frame"]

PROFILES: tuple[str, ...] = ("ur10e", "ideal")

INF = math.inf


@dataclass(frozen=True)
class ProfileParam:
    """One element of the fidelity profile, as a node parameter would declare it.

    Attributes
    ----------
    name : parameter name (a field of :class:`FidelityProfile`).
    default : value on the ``ur10e`` profile.
    ideal : value on the ``ideal`` profile (``inf`` = the limit is off).
    unit : unit of the value.
    low, high : inclusive valid range of a finite value; ``ideal`` is also valid when it is ``inf``.
    source : where the ``ur10e`` default comes from (datasheet, driver file, the fidelity brief, assumption).
    doc : what it models, one line.
    """

    name: str
    default: float
    ideal: float
    unit: str
    low: float
    high: float
    source: str
    doc: str

    def check(self, value: object) -> float:
        """``value`` as a float, or ConfigError naming the parameter and its valid values."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(self.name, f"must be a number ({self.allowed()}), got {value!r}")
        v = float(value)
        if v == self.ideal == INF or self.low <= v <= self.high:  # NaN fails both
            return v
        raise ConfigError(self.name, f"must be {self.allowed()}, got {v:g}")

    def allowed(self) -> str:
        """The valid values, as a user would type them."""
        off = " or inf (off)" if self.ideal == INF else ""
        return f"{self.low:g} ... {self.high:g} {self.unit}{off}"


_DS = "UR10e datasheet (docs/ur_driver.md, Force/torque sensor)"
PARAMS: tuple[ProfileParam, ...] = (
    # ---- two drivers, two cycles
    ProfileParam("clock_phase_max", 0.002, 0.0, "s", 0.0, 0.002,
                 "the fidelity brief (one 500 Hz cycle, ur10e_update_rate.yaml)",
                 "the right arm's cycle phase after the left's is drawn uniform in [0, this) per run"),
    ProfileParam("clock_jitter", 20e-6, 0.0, "s", 0.0, 200e-6, "assumption",
                 "σ of each cycle's start about its nominal time (white, clipped at ±period/4)"),
    ProfileParam("stamp_gap", 30e-6, 0.0, "s", 0.0, 500e-6,
                 "ros2_control >= 4.21: one now() per controller, 'tens of µs' (docs/ur_driver.md); value assumed",
                 "mean delay of the wrench stamp after the joint-state stamp of the same cycle"),
    ProfileParam("stamp_gap_spread", 10e-6, 0.0, "s", 0.0, 500e-6, "assumption",
                 "the gap is uniform in stamp_gap ± this (must stay below stamp_gap)"),
    # ---- the wrist F/T sensor
    ProfileParam("ft_noise_force", 1.0, 0.0, "N", 0.0, 50.0, "the fidelity brief (below the datasheet precision 5.0 N)",
                 "σ of the white noise per force axis"),
    ProfileParam("ft_noise_torque", 0.03, 0.0, "N m", 0.0, 5.0,
                 "the fidelity brief (below the datasheet precision 0.2 N m)", "σ of the white noise per torque axis"),
    ProfileParam("ft_bias_force", 5.5, 0.0, "N", 0.0, 100.0, f"{_DS}: accuracy 5.5 N",
                 "start-up bias per force axis, uniform in ±this"),
    ProfileParam("ft_bias_torque", 0.5, 0.0, "N m", 0.0, 10.0, f"{_DS}: accuracy 0.5 N m",
                 "start-up bias per torque axis, uniform in ±this"),
    ProfileParam("ft_drift_force", 0.05, 0.0, "N/√s", 0.0, 10.0,
                 "assumption (drift after zeroing reported: ROS 1 driver issue #670)",
                 "random-walk drift per force axis: σ grows as this·√t"),
    ProfileParam("ft_drift_torque", 0.002, 0.0, "N m/√s", 0.0, 1.0, "assumption (as ft_drift_force)",
                 "random-walk drift per torque axis: σ grows as this·√t"),
    ProfileParam("ft_scale_error", 0.02, 0.0, "1", 0.0, 0.5, "the fidelity brief (assumption)",
                 "per-axis gain error, uniform in ±this"),
    ProfileParam("ft_range_force", 100.0, INF, "N", 1.0, 1e4, f"{_DS}: range 100 N",
                 "the reading saturates at ±this per force axis"),
    ProfileParam("ft_range_torque", 10.0, INF, "N m", 0.1, 1e3, f"{_DS}: range 10 N m",
                 "the reading saturates at ±this per torque axis"),
    ProfileParam("payload_error", 0.1, 0.0, "1", -1.0, 1.0,
                 "the fidelity brief; compensation with the configured payload: third-party docs (docs/ur_driver.md)",
                 "configured payload = (1 + this)·(palm + pad mass): the reading keeps −this·m_tool·g"),
    ProfileParam("zero_residual_force", 0.3, 0.0, "N", 0.0, 10.0, "the fidelity brief ('<= 0.3 N')",
                 "zero_ftsensor leaves a residual uniform in ±this per force axis"),
    ProfileParam("zero_residual_torque", 0.01, 0.0, "N m", 0.0, 1.0, "assumption",
                 "zero_ftsensor leaves a residual uniform in ±this per torque axis"),
    # ---- the command path
    ProfileParam("cmd_accel", 40.0, INF, "rad/s²", 0.1, 1e4,
                 "driver's external_control.urscript: speedj(qd, 40.0, steptime) (docs/ur_driver.md)",
                 "per-joint acceleration limit of the speedj setpoint"),
    ProfileParam("cmd_latency", 0.004, 0.0, "s", 0.0, 0.5,
                 "the fidelity brief; not found in the driver sources (unverified, docs/ur_driver.md)",
                 "transport + cycle delay from a command's arrival to the robot acting on it"),
    ProfileParam("cmd_lag", 0.010, 0.0, "s", 0.0, 0.5, "assumption",
                 "time constant of the joint velocity loop's first-order lag"),
    ProfileParam("speed_scaling", 1.0, 1.0, "1", 0.01, 1.0, "driver: speed slider at 100 % (assumption)",
                 "the speed slider's factor on every commanded velocity (published as speed_scaling)"),
    # ---- protective stop
    ProfileParam("stop_time", 0.3, 0.3, "s", 0.01, 2.0, "assumption (a category-1 style stop)",
                 "a protective stop brings every joint to rest linearly within this"),
    ProfileParam("tcp_force_limit", 150.0, INF, "N", 1.0, 1e4,
                 "UR e-Series safety 'Force' limit, Normal preset (UR user manual; not in docs/ur_driver.md)",
                 "a TCP force above this triggers a protective stop"),
    ProfileParam("joint_speed_factor", 1.0, INF, "1", 0.1, 10.0,
                 "UR10e joint-speed limits = scene limits.qd_hw_max (factor 1: assumption)",
                 "a joint faster than this·limits.qd_hw_max triggers a protective stop"),
)
PARAM: dict[str, ProfileParam] = {p.name: p for p in PARAMS}


@dataclass(frozen=True)
class FidelityProfile:
    """How a simulated arm differs from the ideal one; build it with :func:`fidelity_profile`.

    Each numeric field is one row of :data:`PARAMS` (its default, unit, range and source are there and in
    docs/fidelity.md); the ``ur10e`` defaults are given here in brackets.

    Attributes
    ----------
    name : "ur10e" or "ideal" (the profile the values started from; sets the wrench ``frame_id``).
    seed : non-negative integer seeding every random draw (with the side).
    clock_phase_max : s [0.002], the right arm's cycle phase after the left's is uniform in [0, this).
    clock_jitter : s [20 µs], σ of each cycle's start time.
    stamp_gap : s [30 µs], mean gap of the wrench stamp after the joint-state stamp.
    stamp_gap_spread : s [10 µs], the gap is uniform in stamp_gap ± this.
    ft_noise_force, ft_noise_torque : N [1.0], N m [0.03], white-noise σ per axis.
    ft_bias_force, ft_bias_torque : N [5.5], N m [0.5], start-up bias uniform in ±this per axis.
    ft_drift_force, ft_drift_torque : N/√s [0.05], N m/√s [0.002], random-walk drift rate per axis.
    ft_scale_error : 1 [0.02], per-axis gain error uniform in ±this.
    ft_range_force, ft_range_torque : N [100], N m [10], saturation per axis (inf = none).
    payload_error : 1 [0.1], configured payload = (1 + this)·true palm + pad mass.
    zero_residual_force, zero_residual_torque : N [0.3], N m [0.01], residual left by zero_ftsensor.
    cmd_accel : rad/s² [40], per-joint acceleration limit of speedj (inf = none).
    cmd_latency : s [0.004], command arrival -> robot acts.
    cmd_lag : s [0.010], joint velocity loop time constant.
    speed_scaling : 1 [1.0], speed slider factor on commands.
    stop_time : s [0.3], protective stop: rest within this.
    tcp_force_limit : N [150], safety TCP force limit (inf = none).
    joint_speed_factor : 1 [1.0], safety joint-speed limit as a factor on limits.qd_hw_max (inf = none).
    """

    name: str
    seed: int
    clock_phase_max: float
    clock_jitter: float
    stamp_gap: float
    stamp_gap_spread: float
    ft_noise_force: float
    ft_noise_torque: float
    ft_bias_force: float
    ft_bias_torque: float
    ft_drift_force: float
    ft_drift_torque: float
    ft_scale_error: float
    ft_range_force: float
    ft_range_torque: float
    payload_error: float
    zero_residual_force: float
    zero_residual_torque: float
    cmd_accel: float
    cmd_latency: float
    cmd_lag: float
    speed_scaling: float
    stop_time: float
    tcp_force_limit: float
    joint_speed_factor: float

    def __post_init__(self) -> None:
        if self.name not in PROFILES:
            raise ConfigError("fidelity", f"must be {' | '.join(PROFILES)}, got {self.name!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) or self.seed < 0:
            raise ConfigError("seed", f"must be a non-negative integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        for p in PARAMS:
            object.__setattr__(self, p.name, p.check(getattr(self, p.name)))
        # the wrench stamp must come after the joint-state stamp of its cycle, never with it
        if self.stamp_gap_spread >= self.stamp_gap and not self.stamp_gap == self.stamp_gap_spread == 0.0:
            raise ConfigError("stamp_gap_spread", f"must be below stamp_gap = {self.stamp_gap:g} s (or both 0), "
                                                  f"got {self.stamp_gap_spread:g} s")

    def values(self) -> dict[str, float]:
        """The numeric elements by name (the rows of :data:`PARAMS`)."""
        return {p.name: getattr(self, p.name) for p in PARAMS}


def fidelity_profile(name: str = "ur10e", seed: int = 0, **overrides: float) -> FidelityProfile:
    """The named profile with some elements changed.

    Parameters
    ----------
    name : "ur10e" (every element at its :data:`PARAMS` default) or "ideal" (every error off).
    seed : non-negative integer seeding the random draws.
    **overrides : element name -> value (units of :data:`PARAMS`).

    Raises
    ------
    ConfigError
        An unknown profile or element name, or a value out of its range (the message names it).
    """
    if name not in PROFILES:
        raise ConfigError("fidelity", f"must be {' | '.join(PROFILES)}, got {name!r}")
    values = {p.name: (p.default if name == "ur10e" else p.ideal) for p in PARAMS}
    for key, v in overrides.items():
        if key not in PARAM:
            raise ConfigError(key, f"is not a fidelity parameter; known: {', '.join(PARAM)}")
        values[key] = v
    return FidelityProfile(name=name, seed=seed, **values)


def node_overrides(values: Mapping[str, float]) -> dict[str, float]:
    """The node parameters a user changed: those of ``values`` that differ from their ``ur10e`` default.

    Nodes declare every element with its ``ur10e`` default; passing only the changed ones as
    ``overrides`` keeps ``fidelity:=ideal`` ideal unless an element is set explicitly.
    """
    return {k: float(v) for k, v in values.items() if k in PARAM and float(v) != PARAM[k].default}


def wrench_frame(profile: str, side: str) -> str:
    """The ``frame_id`` of ``side``'s wrench on a profile: the driver's (>= 3.8.0) ``<side>_tool0_controller``
    on ``ur10e``, the simulator's palm ``<side>_palm`` on ``ideal`` (what the controllers' frame check expects)."""
    return f"{side}_tool0_controller" if profile == "ur10e" else f"{side}_palm"


# ---------------------------------------------------------------------------------------------- the arm
_STREAM_CLOCK, _STREAM_SENSOR, _STREAM_STATE = 0, 1, 2
_BLOCK = 4096  # cycles of clock jitter drawn at once, so stamps(k) is a pure function of k
_EPS_T = 1e-9  # s; activation times this close to a step boundary fall on it (sim time is a float sum)
HOLD_GAIN = 20.0  # 1/s, tracking of the integrated joint-position setpoint (assumption: speedj is position-exact)


class DriverArm:
    """One UR10e with its driver: clock, F/T sensor, command path, program state, safety stop.

    Parameters
    ----------
    profile : the fidelity profile.
    side : "left" or "right".
    qd_limit : (6,) rad/s, the joint-speed limits (scene ``limits.qd_hw_max``).
    tool_mass : kg, the true mass below the F/T sensor (palm disc + pad).
    tool_com : (3,) m, its centre of mass in the TCP frame.
    gravity : (3,) m/s², gravity in F_0 (scene ``g_vec``).
    dt : s, the control cycle and physics step (0.002 at 500 Hz).
    wrench_sign : +1, or −1 under a ``sign`` fault (the whole reading flipped).
    tare_fail : True under a ``tare_fail`` fault (``zero_ftsensor`` fails and changes nothing).
    wrong_frame : True under a ``frame`` fault (the wrench's ``frame_id`` is a pre-3.8.0 driver's ``<side>_tool0``).

    Attributes
    ----------
    phase : s, this arm's cycle phase (0 on the left arm, the reference; uniform in [0, clock_phase_max)
        on the right one).
    bias : (6,) [N, N m], the start-up bias drawn for this run.
    scale : (6,) 1, the per-axis gain 1 + scale error drawn for this run.
    drift : (6,) [N, N m], the random-walk drift at the last reading.

    Notes
    -----
    Random draws come from three streams seeded by (profile.seed, side, stream): clock, sensor and
    the draws of ``zero_ftsensor``, so the stamps do not depend on how often the wrench is read, and
    nothing depends on the other arm.
    """

    def __init__(self, profile: FidelityProfile, side: str, qd_limit: Sequence[float] | np.ndarray,
                 tool_mass: float, tool_com: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
                 gravity: Sequence[float] | np.ndarray = (0.0, 0.0, -9.81), dt: float = 0.002,
                 wrench_sign: float = 1.0, tare_fail: bool = False, wrong_frame: bool = False) -> None:
        if side not in SIDES:
            raise ConfigError("side", f"must be {' | '.join(SIDES)}, got {side!r}")
        qd_limit = np.asarray(qd_limit, dtype=float)
        if qd_limit.shape != (6,) or not np.all(qd_limit > 0):
            raise ConfigError("limits.qd_hw_max", f"must be 6 positive joint speeds (rad/s), got {qd_limit}")
        if not (math.isfinite(tool_mass) and tool_mass >= 0):
            raise ConfigError("tool_mass", f"must be a mass >= 0 kg, got {tool_mass!r}")
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError("dt", f"must be a step > 0 s, got {dt!r}")
        if wrench_sign not in (1.0, -1.0):
            raise ConfigError("wrench_sign", f"must be 1 or -1, got {wrench_sign!r}")
        p = profile
        self.profile = p
        self.side = side
        self.dt = float(dt)
        self._sign = float(wrench_sign)
        self._tare_fail = bool(tare_fail)
        self._wrong_frame = bool(wrong_frame)
        self._qd_safety = p.joint_speed_factor * qd_limit
        self._tool_mass = float(tool_mass)
        self._tool_com = np.asarray(tool_com, dtype=float).reshape(3)
        self._g = np.asarray(gravity, dtype=float).reshape(3)
        j = SIDES.index(side)
        self._seq = {s: np.random.SeedSequence(p.seed, spawn_key=(j, s)) for s in
                     (_STREAM_CLOCK, _STREAM_SENSOR, _STREAM_STATE)}
        # ---- clock: the left arm is the reference, the right one runs at a random phase after it
        clock = np.random.default_rng(self._seq[_STREAM_CLOCK])
        self.phase = float(clock.uniform(0.0, p.clock_phase_max)) if side == "right" else 0.0
        self._block: tuple[int, np.ndarray, np.ndarray] | None = None
        # ---- sensor: per-run draws, then the noise/drift stream
        self._rng = np.random.default_rng(self._seq[_STREAM_SENSOR])
        self._sigma = np.repeat([p.ft_noise_force, p.ft_noise_torque], 3)
        self._drift_rate = np.repeat([p.ft_drift_force, p.ft_drift_torque], 3)
        self._range = np.repeat([p.ft_range_force, p.ft_range_torque], 3)
        self.bias = self._rng.uniform(-1.0, 1.0, 6) * np.repeat([p.ft_bias_force, p.ft_bias_torque], 3)
        self.scale = 1.0 + self._rng.uniform(-p.ft_scale_error, p.ft_scale_error, 6)
        self.drift = np.zeros(6)
        self._offset = np.zeros(6)
        self._clean = self.bias.copy()  # last noise-free reading before the offset (what zero() sees)
        self._t_read: float | None = None
        self._state_rng = np.random.default_rng(self._seq[_STREAM_STATE])
        # ---- command path and robot state
        self._pending: list[tuple[float, np.ndarray]] = []  # (activation time, qd) in arrival order
        self._target = np.zeros(6)
        self._v_sp = np.zeros(6)  # speedj setpoint
        self._v = np.zeros(6)  # joint velocity after the velocity loop
        self._lag_alpha = 1.0 if p.cmd_lag == 0.0 else 1.0 - math.exp(-self.dt / p.cmd_lag)
        self._running = True
        self._pstop = False
        # pass-through fast paths (the ideal profile): 500 Hz, two arms, every reading and every step
        self._exact_sensor = all(getattr(p, n) == 0.0 for n in (
            "ft_noise_force", "ft_noise_torque", "ft_bias_force", "ft_bias_torque", "ft_drift_force", "ft_drift_torque",
            "ft_scale_error", "payload_error", "zero_residual_force", "zero_residual_torque")) and \
            p.ft_range_force == INF and p.ft_range_torque == INF
        self._exact_command = (p.cmd_latency == 0.0 and p.cmd_accel == INF and p.cmd_lag == 0.0
                               and p.speed_scaling == 1.0)
        self._unlimited = p.tcp_force_limit == INF and p.joint_speed_factor == INF
        self._brake: tuple[float | None, np.ndarray] | None = None  # (start time, velocity at the stop)
        self._q_ref: np.ndarray | None = None  # joint-position setpoint: the integral of the applied velocity
        self._reason = ""

    # ------------------------------------------------------------------------------------- properties
    @property
    def frame_id(self) -> str:
        """``frame_id`` of the wrench (:func:`wrench_frame`); a pre-3.8.0 driver's ``<side>_tool0`` under a
        ``frame`` fault."""
        if self._wrong_frame:
            return f"{self.side}_tool0"
        return wrench_frame(self.profile.name, self.side)

    @property
    def program_running(self) -> bool:
        """``robot_program_running``: the external-control program is running and takes commands."""
        return self._running

    @property
    def protective_stopped(self) -> bool:
        """True from a protective stop until ``dashboard_play``."""
        return self._pstop

    @property
    def reason(self) -> str:
        """Why the program is not running ('' while it is)."""
        return self._reason

    @property
    def speed_scaling(self) -> float:
        """``speed_scaling`` as the speed_scaling_state_broadcaster publishes it, 1 = 100 %."""
        return self.profile.speed_scaling

    # ------------------------------------------------------------------------------------------ clock
    def stamps(self, k: int, t: float) -> tuple[float, float]:
        """Stamps of cycle ``k``: the readings after the k-th physics step, which ends at time ``t`` (s).

        Parameters
        ----------
        k : index of the physics step (0, 1, ...), selects the cycle's jitter and gap draws.
        t : s, the time the step ends on the publisher's clock (sim time, or the realtime node's clock).

        Returns
        -------
        (t_joint_state, t_wrench) = (t + phase + jitter_k, t_joint_state + gap_k), s: each arm's
        joint-state and wrench broadcasters stamp with their own ``now()``. A pure function of (k, t).
        """
        b = k // _BLOCK
        if self._block is None or self._block[0] != b:
            rng = np.random.default_rng(np.random.SeedSequence(self.profile.seed,
                                                                spawn_key=(SIDES.index(self.side), _STREAM_CLOCK, b)))
            p = self.profile
            lim = self.dt / 4  # keeps the stamps of one arm in their cycle's order
            jitter = np.clip(rng.normal(0.0, 1.0, _BLOCK) * p.clock_jitter, -lim, lim)
            gap = p.stamp_gap + rng.uniform(-p.stamp_gap_spread, p.stamp_gap_spread, _BLOCK)
            self._block = (b, jitter, gap)
        i = k - b * _BLOCK
        t_js = t + self.phase + float(self._block[1][i])
        return t_js, t_js + float(self._block[2][i])

    @staticmethod
    def joint_reading(q: np.ndarray, qd: np.ndarray, lead: float) -> np.ndarray:
        """(6,) rad, the joint angles published with a stamp ``lead`` s after the end of the physics step that gave
        ``q``, ``qd`` (6,): the arm's state at that instant, q + q̇·lead (lead = the joint-state stamp of
        :meth:`stamps` minus the step's end; a command answering these readings cannot act before it either).

        The physics steps both arms together, while each driver stamps at its own cycle (:meth:`stamps`: the right
        arm ``phase`` later). A real arm's stamp is the time of its measurement; readings stamped up to 2 ms late
        without moving the state put one controller's plan clock that far ahead of the other's, and the palms,
        moving along their normals, then squeezed 1.7 N RMS off the plan (0.56 N with the state moved).
        """
        return q + qd * lead

    # ----------------------------------------------------------------------------------------- sensor
    def wrench_reading(self, t: float, true_wrench: np.ndarray, R_0tcp: np.ndarray) -> np.ndarray:
        """The F/T wrench the driver publishes at time ``t``.

        Parameters
        ----------
        t : s, time of the reading (non-decreasing between calls; the drift advances by the difference).
        true_wrench : (6,) [f (N), t (N m)], environment on the tool, TCP axes, about the TCP, with the
            true payload compensated (the simulator's reading).
        R_0tcp : (3, 3) orientation of the TCP (palm) frame in F_0: turns gravity into TCP axes.

        Returns
        -------
        (6,) [f (N), t (N m)] reading (module doc for the model).
        """
        if self._exact_sensor:  # a perfect sensor: no offset to remove, the reading is the wrench
            return self._sign * np.asarray(true_wrench, dtype=float)
        if self._t_read is not None and t > self._t_read:
            self.drift += self._drift_rate * math.sqrt(t - self._t_read) * self._rng.standard_normal(6)
        if self._t_read is None or t > self._t_read:
            self._t_read = t
        w = np.asarray(true_wrench, dtype=float)
        if self.profile.payload_error != 0.0:
            # the driver subtracts the weight of the payload it was told, (1 + e)·m, not m
            f = -self.profile.payload_error * self._tool_mass * (np.asarray(R_0tcp, dtype=float).T @ self._g)
            c = self._tool_com
            # c × f written out: np.cross costs ~25 µs a call, ten times this
            w = w + np.array([f[0], f[1], f[2], c[1] * f[2] - c[2] * f[1], c[2] * f[0] - c[0] * f[2],
                              c[0] * f[1] - c[1] * f[0]])
        raw = self.scale * w + self.bias + self.drift
        # the sensor saturates on what it measures (noise included); zero() sees the noise-free value
        # minimum/maximum rather than np.clip: a third of the cost, and this runs twice per arm every 2 ms
        self._clean = np.minimum(np.maximum(raw, -self._range), self._range)
        noisy = np.minimum(np.maximum(raw + self._sigma * self._rng.standard_normal(6), -self._range), self._range)
        return self._sign * (noisy - self._offset)

    def zero_ftsensor(self) -> bool:
        """``zero_ftsensor``: remove the current offset (bias, drift and the load now on the sensor).

        Leaves a residual uniform in ±zero_residual per axis. Under ``tare_fail`` it answers False
        and changes nothing.
        """
        if self._tare_fail:
            return False
        if self._exact_sensor:  # nothing to remove
            return True
        p = self.profile
        residual = self._state_rng.uniform(-1.0, 1.0, 6) * np.repeat([p.zero_residual_force,
                                                                      p.zero_residual_torque], 3)
        self._offset = self._clean - residual
        return True

    # ----------------------------------------------------------------------------------- command path
    def cmd(self, t: float, qd: np.ndarray) -> None:
        """A velocity command (6,) rad/s received at time ``t`` (s); ignored while the program is not running."""
        if self._running:
            self._pending.append((t + self.profile.cmd_latency, np.asarray(qd, dtype=float).copy()))

    def applied_qd(self, t: float, dt: float, q: np.ndarray | None = None) -> np.ndarray:
        """The joint velocity (6,) rad/s to apply over the physics step [t, t + dt]: its value at t + dt.

        ``q`` (6,) rad, the measured joint angles at t: the robot executes velocities by integrating them to
        joint-position setpoints (speedj), so a load does not make it creep: the integral of the applied
        velocity is tracked with ``HOLD_GAIN``, and a stopped arm holds the angles it stopped at. Without ``q``
        (or on a profile with a perfect command path) the velocity is applied as it is, and a velocity-servoed
        simulated arm under load creeps.
        """
        v = self._velocity(t, dt)
        if q is None or self._exact_command:
            return v
        q = np.asarray(q, dtype=float)
        if self._q_ref is None:
            self._q_ref = q.copy()
        out = v + HOLD_GAIN * (self._q_ref - q)
        self._q_ref = self._q_ref + v * dt
        return out

    def _velocity(self, t: float, dt: float) -> np.ndarray:
        """The joint velocity the command path (or a stop's braking) gives over [t, t + dt]."""
        if self._brake is not None:
            return self._braking(t, dt)
        if self._exact_command and self._running:  # the latest command, at once
            if self._pending:
                self._target = self._pending[-1][1]
                self._pending.clear()
            return self._target.copy()
        end = t + dt
        # commands whose activation falls inside the step switch the target part way through it
        while self._pending and self._pending[0][0] <= t + _EPS_T:
            self._target = self._pending.pop(0)[1]
        cur = t
        while self._pending and self._pending[0][0] < end - _EPS_T:
            t_act, qd = self._pending.pop(0)
            self._speedj(t_act - cur)
            self._target, cur = qd, t_act
        self._speedj(end - cur)
        if self._lag_alpha == 1.0:
            self._v = self._v_sp.copy()
        else:
            self._v = self._v + self._lag_alpha * (self._v_sp - self._v)
        return self._v.copy()

    def _speedj(self, h: float) -> None:
        """Move the setpoint toward the (scaled) target for ``h`` s at no more than the acceleration limit."""
        goal = self._target * self.profile.speed_scaling if self._running else np.zeros(6)
        a = self.profile.cmd_accel
        if a == INF:
            self._v_sp = goal.copy()
        elif h > 0:
            self._v_sp = self._v_sp + np.clip(goal - self._v_sp, -a * h, a * h)

    def _braking(self, t: float, dt: float) -> np.ndarray:
        """Protective stop: every joint ramps linearly from its velocity at the stop to rest in stop_time."""
        t0, v0 = self._brake
        if t0 is None:  # the stop starts with the first step after it was called
            t0 = t
            self._brake = (t0, v0)
        frac = max(0.0, 1.0 - (t + dt - t0) / self.profile.stop_time)
        self._v = v0 * frac
        self._v_sp = self._v.copy()
        if frac == 0.0:
            self._brake = None
        return self._v.copy()

    # ------------------------------------------------------------------------------- program and stops
    def _stop_program(self, reason: str) -> None:
        self._running = False
        self._reason = reason
        self._pending.clear()  # the hardware interface sends nothing while the program is not running
        self._target = np.zeros(6)

    def _program_ends(self, reason: str) -> None:
        """The program stops while the arm may move: it brakes to rest within stop_time, like a protective
        stop (assumption: the sources do not say how a stopped speedj decelerates; docs/fidelity.md)."""
        if self._running:
            self._stop_program(reason)
            if self._brake is None:
                self._brake = (None, self._v.copy())

    def hand_back_control(self) -> bool:
        """``io_and_status_controller/hand_back_control``: the external-control program ends, the arm brakes."""
        self._program_ends("hand_back_control")
        return True

    def dashboard_stop(self) -> bool:
        """``dashboard_client/stop``: the program stops; the arm brakes to rest within stop_time."""
        self._program_ends("dashboard stop")
        return True

    def dashboard_play(self) -> bool:
        """``dashboard_client/play``: the program runs again and a protective stop is cleared.

        The held command is not resumed: the velocity controller restarts empty, so the arm stays at
        rest until a new command arrives.
        """
        self._running = True
        self._pstop = False
        self._reason = ""
        self._target = np.zeros(6)
        return True

    def protective_stop(self, reason: str) -> None:
        """A protective stop (scheduled fault or safety limit): brake to rest within stop_time, program off."""
        if self._pstop:
            return
        self._stop_program(f"protective stop: {reason}")
        self._pstop = True
        self._brake = (None, self._v.copy())

    def check_safety(self, tcp_force: np.ndarray, qd: np.ndarray) -> bool:
        """The robot's own safety limits on the state after a step; a violation is a protective stop.

        Parameters
        ----------
        tcp_force : (3,) N, force at the TCP (any axes: its norm is checked; the true force, as the
            robot estimates it from its joint torques, not the F/T reading).
        qd : (6,) rad/s, measured joint velocities.

        Returns
        -------
        True when this call triggered a protective stop.
        """
        if self._pstop or self._unlimited:
            return False
        f = float(np.linalg.norm(tcp_force))
        if f > self.profile.tcp_force_limit:
            self.protective_stop(f"TCP force {f:.1f} N > tcp_force_limit {self.profile.tcp_force_limit:g} N")
            return True
        over = np.abs(np.asarray(qd, dtype=float)) > self._qd_safety
        if over.any():
            j = int(np.argmax(over))
            self.protective_stop(f"joint {j + 1} speed {abs(qd[j]):.3f} rad/s > {self._qd_safety[j]:.3f} rad/s")
            return True
        return False
