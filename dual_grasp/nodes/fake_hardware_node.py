"""fake_hardware_node: the MuJoCo simulator (dual_grasp.sim) behind the UR ROS 2 driver topics.

At start-up it builds the scene with the box on its support at the start of the shipped motion
``motion`` and the arms at that start (the IK branch nearest their home postures, as the planner
takes it), so it offers the drivers' topics and services before any plan, as a real driver does from
its start: in realtime it streams at rest from the start of :meth:`FakeHardwareNode.spin`. The first
``/dual_grasp/plan`` rebuilds the scene at its start (the arms' q(0), the box pose) if the scene stands
elsewhere ("moved the arms to the plan's start"; the clock runs on), e.g. a plan of another path.
The support is removed when the node's clock reaches the plan's stamp (s = 0, i.e. after the
controllers' pre-squeeze) once the palms take the box off it (:meth:`dual_grasp.sim.Simulator.palms_squeeze`).
In lockstep nothing is stepped before the
first plan (the lockstep clock only advances as the controllers answer, and the plan's stamp is on
that clock: sim time 0 is the plan's arrival, as before); the services answer and
``robot_program_running`` is latched meanwhile. Every 2 ms step it publishes ``/clock``,
``/<side>/joint_states``, ``/<side>/force_torque_sensor_broadcaster/wrench`` (UR-driver convention,
frame ``<side>_tool0_controller``; ``<side>_palm`` on ``ideal``), ``/sim/object_pose`` and
``/sim/<side>/contact_wrench`` (palm on object, F_0, about the contact point), and takes
``/<side>/forward_velocity_controller/commands``.

The 500 Hz topics are published as serialized bytes and the commands subscribed raw, through the
codecs of :mod:`dual_grasp.nodes.cdr` (no per-step message objects; README, "What the nodes do per 2 ms step").

Modes (parameter ``mode``): ``lockstep`` — sim time, one step as soon as both controllers have
answered the last readings (run the controllers with ``trigger:=joint_states watchdog:=false``);
the stamps and ``/clock`` are the sim time.
``realtime`` — on the system clock, like the UR driver: the stamps (and ``/clock``) are the sim time
counted from the system time of its first reading, so the other nodes run with
``use_sim_time:=false`` as on the robots, and nobody has to follow a 500 Hz ``/clock``. Counting sim
time rather than reading the system time keeps the stamps true to the physics when a step comes late
(the plan reference of controllers stepping on these stamps then waits for the arms, instead of
running ahead of them by the lateness: 6-11 mm of slip across processes when stamped with the system
time); from the first plan on they fall behind the system time by the accumulated lateness (``late`` in
the period statistics). Before it, at rest, stamps that fell ``RESYNC`` (10 ms) behind the system time are
put back on it, as a driver's would be (a loaded machine's fake otherwise drifts behind by seconds, which
``dual-grasp preflight`` rightly reports as stamps off the system clock).
:meth:`FakeHardwareNode.spin` owns the executor's thread: it takes messages while it
waits for each absolute 2 ms wall-clock deadline (:class:`dual_grasp.sim.pacing.Pacer`, polling the last
``spin_wait`` s instead of sleeping) and steps with the latest commands at the deadline, at SCHED_FIFO
priority ``realtime_priority`` where the OS allows it, holding ``/dev/cpu_dma_latency`` at
``cpu_dma_latency`` µs meanwhile (as cyclictest does): at 0 the idle CPUs poll instead of halting, so
a wake-up is not left to the hypervisor (a 0.5 ms sleep overshoots by p99 90 µs instead of 540 µs on
this VM). One thread, so a step never waits for the GIL held by a preempted executor thread. Its
period statistics are logged when the node is destroyed (:attr:`FakeHardwareNode.period_summary`).
Run it in a process of its own (the demo's ``--processes``): controllers sharing its thread delay its
steps.
Parameters: ``mode``, ``scene_file`` ('' = shipped), ``motion`` (the start-up posture), ``stream_at_rest``
(realtime: false = nothing before the first plan, as in lockstep; the demo's, whose planner and recorder
share the cores with the 500 Hz loops), ``drivers`` (the
arms whose driver runs: a cell with one driver down offers only the other's topics and services; the
other arm stands still), ``realtime_priority`` (1-99, 0 = normal scheduling; default 50), ``spin_wait``
(s, default 0.0002), ``cpu_dma_latency`` (µs, default 0; −1 = leave the system's setting), the fidelity
profile, ``fault`` and ``fault_clock`` (``plan``: a fault's T is plan time and no timed fault acts before a
plan; ``startup``: T counts from the first reading, for checks without a plan such as ``dual-grasp
preflight`` against a stalled stream), ``mass_change`` (``FACTOR@T``: the box's mass and inertia scaled by
FACTOR at T s after s = 0 of the first plan, always on the plan's clock; '' = none).
"""

from __future__ import annotations

import contextlib
import math
import os
import struct
import time
from collections.abc import Callable, Iterator, Sequence

import mujoco
import numpy as np
from dual_grasp_msgs.msg import GraspPlan
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.executors import Executor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Float64MultiArray
from std_srvs.srv import Trigger

from dual_grasp import topics
from dual_grasp.errors import DualGraspError
from dual_grasp.model.kinematics import UR10E_DH, Arm
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import ObjectMotion, motion_path, rot_xyz
from dual_grasp.model.scene import SIDES, Scene, load_scene
from dual_grasp.nodes import cdr
from dual_grasp.nodes._runner import freeze_heap, run_node, sched_fifo
from dual_grasp.nodes.convert import joint_names, plan_from_cdr
from dual_grasp.nodes.interfaces import LATCHED_QOS, PLAN_QOS
from dual_grasp.nodes.params import NodeParam, declare
from dual_grasp.sim.driver import PARAMS as DRIVER_PARAMS
from dual_grasp.sim.driver import PROFILES, DriverArm, fidelity_profile, node_overrides
from dual_grasp.sim.faults import FaultSchedule
from dual_grasp.sim.pacing import Pacer, PeriodSummary
from dual_grasp.sim.simulator import MassChange, Readings, Simulator

MODES = ("lockstep", "realtime")
FAULT_CLOCKS = ("plan", "startup")
DRIVERS = ("left,right", "left", "right")
START_TOLERANCE = 1e-6  # rad and m: a plan whose start differs from where the scene stands by more rebuilds it there
RESYNC = 0.010  # s: realtime, before any plan, stamps that fell this far behind the system time are put back on it
PERIOD = 0.002  # s, one physics step
PAD_DECIMATION = 5  # /sim/<side>/pad_pose every 5th step (100 Hz)
NODE_NAME = "fake_hardware_node"
PARAMS = (
    NodeParam("mode", "lockstep", "lockstep: sim time, a step once both controllers answered; realtime: 2 ms "
              "wall-clock steps", choices=MODES),
    NodeParam("scene_file", "", "scene YAML file; '' = the shipped config/scene.yaml"),
    NodeParam("motion", "6d1", "shipped motion (config/paths) at whose start the arms and the box stand from "
              "start-up, until a plan starting elsewhere arrives"),
    NodeParam("stream_at_rest", True, "realtime: stream from the start, like a driver; false: nothing before the "
              "first plan, as in lockstep (a demo whose planner shares the cores)"),
    NodeParam("drivers", "left,right", "the arms whose UR driver runs (topics, services); the other stands still",
              choices=DRIVERS),
    NodeParam("realtime_priority", 50, "realtime: SCHED_FIFO priority of the stepping thread, 0 = normal scheduling",
              low=0, high=99),
    NodeParam("spin_wait", 0.0002, "realtime: the last part of each period polled instead of slept", "s",
              low=0.0, high=PERIOD),
    NodeParam("cpu_dma_latency", 0, "realtime: /dev/cpu_dma_latency request while stepping, -1 = leave the "
              "system's setting", "µs", low=-1),
    NodeParam("fidelity", "ur10e", "ur10e: two UR10e under two UR drivers (clocks, F/T errors, command path, "
              "program state); ideal: one clock, perfect sensors, instant actuators", choices=PROFILES),
    NodeParam("seed", 0, "seed of the fidelity profile's random draws (bias, phase, noise)", low=0, high=2**31 - 1),
    NodeParam("fault", "", "injected faults, comma-separated KIND:SIDE[@T][+DURATION] (docs/fidelity.md); '' = none"),
    NodeParam("mass_change", "", "the box's mass and inertia scaled by FACTOR at T s after s = 0 of the plan, "
              "FACTOR@T (e.g. 1.2@1.0); '' = none"),
    NodeParam("fault_clock", "plan", "a fault's T: plan time (s = 0 at the plan's stamp; none acts before a plan), "
              "or s since the first reading (checks without a plan)", choices=FAULT_CLOCKS),
    *(NodeParam(p.name, p.default, p.doc, p.unit, low=p.low, high=p.high) for p in DRIVER_PARAMS),
)


class FakeHardwareNode(Node):
    """Thin ROS adapter around :class:`dual_grasp.sim.Simulator`."""

    NODE_NAME = NODE_NAME

    def __init__(self, parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(NODE_NAME, parameter_overrides=parameter_overrides)
        v = declare(self, PARAMS)
        self.mode = str(v["mode"])
        self.scene = load_scene(str(v["scene_file"]) or None)
        self.realtime_priority = int(v["realtime_priority"])
        spin = float(v["spin_wait"])
        self.cpu_dma_latency = int(v["cpu_dma_latency"])
        self.profile = fidelity_profile(str(v["fidelity"]), int(v["seed"]),
                                        **node_overrides({p.name: float(v[p.name]) for p in DRIVER_PARAMS}))
        specs = [f.strip() for f in str(v["fault"]).split(",") if f.strip()]
        self.faults = FaultSchedule.from_specs(specs)
        self.fault_clock = str(v["fault_clock"])
        self.mass_change = MassChange.parse(str(v["mass_change"]), "mass_change")
        self.motion = str(v["motion"])
        self.stream_at_rest = bool(v["stream_at_rest"])
        box, q_left, q_right = start_posture(self.scene, self.motion)
        self.sim = Simulator(self.scene, UR10E_DH, box, q_left, q_right)
        driven = str(v["drivers"]).split(",")
        self.arms: dict[str, DriverArm] = {}  # the arms whose driver runs
        for s in driven:
            mass, com = self.sim.tool(s)
            self.arms[s] = DriverArm(self.profile, s, self.scene.qd_hw_max, mass, com, self.scene.g_vec, PERIOD,
                                     self.faults.wrench_sign(s), self.faults.tare_fail(s), self.faults.wrong_frame(s))
        self._s_prev = -math.inf  # fault time of the previous step (fault schedule)
        self._readings: dict[str, np.ndarray] = {}  # the F/T readings of the last step, as the drivers publish them
        self._t0 = 0.0  # s, the clock at sim time 0 (realtime: set by the first reading)
        self.started = False  # the first reading is out (realtime: spin began; lockstep: the first plan came)
        self.planned = False  # the first plan came (later ones are ignored)
        self.t_release = np.inf
        self._qd = {s: np.zeros(6) for s in SIDES}
        self._lead = {s: 0.0 for s in driven}  # s, how much later than the physics each arm stamped its last readings
        self._answered = {s: False for s in driven}
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK_TOPIC, 10)
        self.pub_js = {s: self.create_publisher(JointState, topics.joint_states_topic(s), qos_profile_sensor_data)
                       for s in driven}
        self.pub_ft = {s: self.create_publisher(WrenchStamped, topics.wrench_topic(s),
                                                qos_profile_sensor_data) for s in driven}
        self.pub_cw = {s: self.create_publisher(WrenchStamped, topics.contact_wrench_topic(s), 10) for s in SIDES}
        self.pub_pose = self.create_publisher(PoseStamped, topics.OBJECT_POSE_TOPIC, 10)
        self.pub_pad = {s: self.create_publisher(PoseStamped, topics.pad_pose_topic(s), 10) for s in SIDES}
        self.pub_running = {s: self.create_publisher(Bool, topics.program_running_topic(s), LATCHED_QOS)
                            for s in driven}
        self.pub_scaling = {s: self.create_publisher(Float64, topics.speed_scaling_topic(s), 10) for s in driven}
        self._running_sent: dict[str, bool | None] = {s: None for s in driven}
        for s in driven:
            for name, call in (("zero_ftsensor", DriverArm.zero_ftsensor),
                               ("hand_back_control", DriverArm.hand_back_control),
                               ("stop", DriverArm.dashboard_stop), ("play", DriverArm.dashboard_play)):
                self.create_service(Trigger, topics.driver_service(s, name),
                                    lambda req, resp, s=s, name=name, call=call: self._on_trigger(s, name, call, resp))
            self.create_subscription(Float64MultiArray, topics.command_topic(s),
                                     lambda data, s=s: self._on_command(s, data), 10, raw=True)
        self.create_subscription(GraspPlan, topics.PLAN_TOPIC, self._on_plan, PLAN_QOS, raw=True)
        self._js = {s: cdr.JointStateCodec(joint_names(s)) for s in driven}
        self._ft = {s: cdr.WrenchStampedCodec(arm.frame_id) for s, arm in self.arms.items()}
        self._cw = cdr.WrenchStampedCodec("world")
        self._pose = cdr.PoseStampedCodec("world")
        self._quat = np.zeros(4)
        self._pacer = Pacer(PERIOD, spin=float(spin))
        if self.mode == "lockstep":
            self.create_timer(0.05, self._kick)  # re-send the inputs of a controller that has not answered
        self.stamp = self.sim_clock()  # s, clock of the last published readings (sim time or system time)
        self.pub_clock.publish(cdr.encode_clock(*cdr.split_ns(round(self.stamp * 1e9))))
        self._publish_running()
        self.steps = 0  # physics steps taken
        self.published = 0  # readings published (one message on each of the 8 topics; /clock has one more)
        self.resent = 0  # joint states + F/T wrenches re-sent by the lockstep watchdog
        self._steps_at_kick = -1
        self.paused = False  # hold the sim still (lockstep: answers are kept; :meth:`resume` steps)
        self.on_step: Callable[[Simulator], None] | None = None  # called after every step (e.g. video frames)
        self._pause_at: tuple[float, Future] | None = None
        faults = ", faults " + ", ".join(f.spec for f in self.faults.faults) if self.faults.faults else ""
        streams = self.mode == "realtime" and self.stream_at_rest
        self.get_logger().info(f"scene built at the start of {self.motion!r} ({self.profile.name} fidelity, seed "
                               f"{self.profile.seed}{faults}; drivers: {', '.join(driven)}); "
                               + ("streaming at rest" if streams else "waiting for a plan"))

    def sim_clock(self) -> float:
        """s, this node's clock: the sim time; in realtime counted from the system time of the first
        reading (before it: the system time), so stamps follow the physics even after a late step."""
        if self.mode == "realtime" and not self.started:
            return time.time()
        return self._t0 + self.sim.t

    def _first_reading(self) -> None:
        """One settling step at rest, published: in lockstep on the first plan, so no reading carries the stamp
        0 (readers take it for "unset"); in realtime when spin begins, which anchors the clock."""
        self.started = True
        if self.mode == "realtime":
            self._t0 = time.time() - self.sim.t
        self._answered = dict.fromkeys(self._answered, False)
        self._publish(self.sim.step(np.zeros(6), np.zeros(6)))
        self.steps += 1

    def _on_plan(self, data: bytes) -> None:
        if self.planned:
            return
        try:
            plan, stamp = plan_from_cdr(data)
        except DualGraspError as exc:
            self.get_logger().error(f"plan rejected: {exc}")
            return
        self.planned = True
        smp = plan.samples
        box = np.eye(4)
        box[:3, :3] = rot_xyz(smp.theta[0])
        box[:3, 3] = smp.r[0]
        # where the scene stands (the box where the support holds it): the arms at rest creep (about 0.8 mm/s of palm
        # under zero velocity commands: a velocity servo without the robot's position hold), so a realtime stream
        # before the plan leaves them off it
        now = self.sim.readings()
        off = max(float(np.max(np.abs(now.q["left"] - smp.q_left[0]))),
                  float(np.max(np.abs(now.q["right"] - smp.q_right[0]))))
        if max(off, float(np.max(np.abs(self.sim.support_pose - box)))) > START_TOLERANCE:
            t = self.sim.t
            self.sim = Simulator(self.scene, UR10E_DH, box, smp.q_left[0], smp.q_right[0])
            self.sim.data.time = t  # the clock runs on (the drivers' command paths and sensors count on it)
            self.get_logger().info(f"moved the arms to the plan's start (up to {off * 1e3:.1f} mrad away)")
        freeze_heap()  # the scene and the plan live as long as the run: out of the collector's full passes
        self.t_release = stamp
        self.get_logger().info(f"plan {plan.motion!r}: the support lets go from t = {self.t_release:.3f} s once "
                               "both palms squeeze the box")
        if self.mode == "lockstep":
            self._first_reading()

    def spin(self, executor: Executor, until: Callable[[], bool] | None = None) -> None:
        """Run ``executor`` (which has this node) until ``until()`` is true (default: the context ends);
        ``run_node``'s loop.

        Lockstep: the executor alone (steps happen in the command callbacks). Realtime: the first reading
        (the clock starts there) comes at once, or with ``stream_at_rest`` false once a plan is in; messages
        are taken while waiting for each deadline and the step runs at it, in this thread, raised to
        SCHED_FIFO ``realtime_priority`` and with the CPU latency request held for the duration (a warning if
        the OS refuses either).
        """
        done = until or (lambda: not self.context.ok())
        if self.mode == "lockstep":
            while not done():
                executor.spin_once(timeout_sec=0.1)
            return
        with self._realtime_priority(), self._cpu_latency():
            while not done():
                if not self.started and (self.planned or self.stream_at_rest):
                    self._first_reading()
                if self.paused or not self.started:
                    executor.spin_once(timeout_sec=0.05)
                    continue
                self._pacer.wait(lambda timeout: executor.spin_once(timeout_sec=timeout))
                if not self.planned and time.time() - self.sim_clock() > RESYNC:
                    self._t0 = time.time() - self.sim.t  # at rest: nothing for a plan reference to run ahead of
                self._step()

    @contextlib.contextmanager
    def _realtime_priority(self) -> Iterator[None]:
        """SCHED_FIFO at ``realtime_priority`` for this thread while inside (0: as it is)."""
        if not self.realtime_priority:
            yield
            return
        with sched_fifo(self.realtime_priority) as refused:
            if refused is not None:
                self.get_logger().warning(f"realtime_priority {self.realtime_priority}: SCHED_FIFO refused "
                                          f"({refused}); stepping at normal priority (grant rtprio in "
                                          "/etc/security/limits.conf, or set realtime_priority:=0)")
            yield

    @contextlib.contextmanager
    def _cpu_latency(self) -> Iterator[None]:
        """``cpu_dma_latency`` µs written to /dev/cpu_dma_latency while inside (the kernel keeps the
        request while the file is open, and drops it when it is closed, also if the process dies)."""
        fd = None
        if self.cpu_dma_latency >= 0:
            try:
                fd = os.open("/dev/cpu_dma_latency", os.O_WRONLY)
                os.write(fd, struct.pack("i", self.cpu_dma_latency))
            except OSError as exc:
                if fd is not None:
                    os.close(fd)
                    fd = None
                self.get_logger().warning(f"cpu_dma_latency {self.cpu_dma_latency}: /dev/cpu_dma_latency refused "
                                          f"({exc}); wake-ups are left to the CPU's idle states "
                                          "(or set cpu_dma_latency:=-1)")
        try:
            yield
        finally:
            if fd is not None:
                os.close(fd)

    @property
    def period_summary(self) -> PeriodSummary:
        """Realtime: period statistics of the stepping loop so far (the settling step is not paced)."""
        return self._pacer.stats.summary()

    def pause_at(self, t: float) -> Future:
        """Pause (as :attr:`paused`) after the first step stamped ``t`` (s, this node's clock) or later;
        the returned future is done then, with that stamp."""
        future = Future()
        self._pause_at = (t, future)
        return future

    def _on_command(self, side: str, data: bytes) -> None:
        try:
            qd = np.array(cdr.decode_float64_array(data))
        except (ValueError, struct.error):
            qd = np.zeros(0)
        self._qd[side] = qd if qd.shape == (6,) and np.all(np.isfinite(qd)) else np.zeros(6)
        # the arms' clock, sim time: a command answers the last readings, and cannot act before their stamp
        self.arms[side].cmd(self.sim.t + self._lead[side], self._qd[side])
        self._answered[side] = True
        if self.mode == "lockstep" and self.started and self._all_answered() and not self.paused:
            self._step()

    def resume(self) -> None:
        """Lockstep: end a pause; steps at once if both controllers have answered meanwhile."""
        self.paused = False
        if self.mode == "lockstep" and self.started and self._all_answered():
            self._step()

    def _kick(self) -> None:
        """Lockstep watchdog: no step for a whole period and a controller still silent (its input was
        lost, or it started late) -> re-send the controllers' inputs with the same stamp; /clock and
        ground truth are not repeated, so their stamps stay strictly increasing."""
        stalled = self.steps == self._steps_at_kick
        self._steps_at_kick = self.steps
        if stalled and self.started and not self.paused and not self._all_answered():
            self._publish(self.sim.readings(), inputs_only=True)

    def _fault_time(self, t: float) -> float:
        """s on the faults' clock at this node's time ``t``: plan time (``-inf`` before a plan), or with
        ``fault_clock: startup`` the time since the first reading."""
        return t - (self._t0 if self.fault_clock == "startup" else self.t_release)

    def _step(self) -> None:
        if self.paused:
            return
        self._answered = dict.fromkeys(self._answered, False)
        t = self.sim_clock()
        if self.sim.supported and t >= self.t_release and self.sim.palms_squeeze():
            self.sim.release_support()
        s_fault = self._fault_time(t)
        for side, arm in self.arms.items():
            for f in self.faults.due(side, self._s_prev, s_fault):
                if f.kind == "protective_stop":
                    arm.protective_stop(f"fault {f.spec}")
                elif f.kind == "program_stop":
                    arm.dashboard_stop()
        self._s_prev = s_fault
        if self.mass_change is not None and t - self.t_release >= self.mass_change.t:
            mass = self.sim.scale_box_mass(self.mass_change.factor)
            self.get_logger().info(f"box mass x{self.mass_change.factor:g} at t = {t:.3f} s "
                                   f"({t - self.t_release:.3f} s after s = 0): {mass:.3f} kg")
            self.mass_change = None
        qd = {s: self.arms[s].applied_qd(self.sim.t, PERIOD, self.sim.joint_angles(s)) if s in self.arms
              else np.zeros(6) for s in SIDES}
        r = self.sim.step(qd["left"], qd["right"])
        for side, arm in self.arms.items():
            if arm.check_safety(r.wrench[side][:3], r.qd[side]):
                self.get_logger().warning(f"{side} arm: {arm.reason}")
        self._publish(r)
        self.steps += 1
        if self.on_step is not None:
            self.on_step(self.sim)
        if self._pause_at is not None and self.stamp >= self._pause_at[0]:
            self.paused = True
            self._pause_at[1].set_result(self.stamp)
            self._pause_at = None

    def _all_answered(self) -> bool:
        """Lockstep: the controllers of both driven arms answered, or the arm whose streams are stalled (its
        controller cannot)."""
        s_fault = self._fault_time(self.sim_clock())
        return all(a or self.faults.stalled(s, s_fault) for s, a in self._answered.items())

    def _publish(self, r: Readings, inputs_only: bool = False) -> None:
        if not inputs_only:  # a re-send keeps the stamp of the readings it repeats
            self.stamp = self.sim_clock()
            self._readings = {s: arm.wrench_reading(r.t, r.wrench[s], self.sim.palm_pose(s)[:3, :3])
                              for s, arm in self.arms.items()}
        sec, nsec = cdr.split_ns(round(self.stamp * 1e9))
        if inputs_only:
            self.resent += 1
        else:
            self.published += 1
            self.pub_clock.publish(cdr.encode_clock(sec, nsec))
        # each arm's driver stamps its broadcasters with its own clock (phase, jitter, gap between them)
        times = {s: arm.stamps(self.steps, self.stamp) for s, arm in self.arms.items()}
        stamps = {s: [cdr.split_ns(round(x * 1e9)) for x in times[s]] for s in self.arms}
        self._lead = {s: times[s][0] - self.stamp for s in self.arms}
        s_fault = self._fault_time(self.stamp)
        live = [s for s in self.arms if not self.faults.stalled(s, s_fault)]
        for s in live:  # wrenches first: a controller stepping on its joint state sees fresh wrenches
            if not self.faults.wrench_stalled(s, s_fault):
                self.pub_ft[s].publish(self._ft[s].encode(*stamps[s][1], self._readings[s].tolist()))
        if not inputs_only:
            self._publish_truth(sec, nsec, r)
            self._publish_running()
            if self.published % 50 == 1:  # speed scaling at 10 Hz
                for s, arm in self.arms.items():
                    self.pub_scaling[s].publish(Float64(data=arm.speed_scaling))
        for s in live:
            q = self.arms[s].joint_reading(r.q[s], r.qd[s], self._lead[s])
            self.pub_js[s].publish(self._js[s].encode(*stamps[s][0], q.tolist(), r.qd[s].tolist()))

    def _publish_running(self) -> None:
        """robot_program_running of each driven arm on every change (transient local)."""
        for s, arm in self.arms.items():
            if arm.program_running != self._running_sent[s]:
                self._running_sent[s] = arm.program_running
                self.pub_running[s].publish(Bool(data=arm.program_running))

    def _on_trigger(self, side: str, name: str, call: Callable[[DriverArm], bool],
                    resp: Trigger.Response) -> Trigger.Response:
        """A driver service (std_srvs/Trigger) of one arm: answered like the UR driver's, success and a message."""
        arm = self.arms[side]
        resp.success = bool(call(arm))
        resp.message = (f"{name}: done" if resp.success else
                        f"{name}: failed" + (f" ({arm.reason})" if arm.reason else ""))
        self.get_logger().info(f"{side} {resp.message}")
        self._publish_running()
        return resp

    def _publish_truth(self, sec: int, nsec: int, r: Readings) -> None:
        for s in SIDES:
            self.pub_cw[s].publish(self._cw.encode(sec, nsec, r.contact_wrench[s].tolist()))
        # the pads' poses at 100 Hz: enough to measure true slip from a bag, and two callbacks fewer per 2 ms for
        # every reader (a single-process realtime run has no time to spare for them)
        if self.published % PAD_DECIMATION == 0:
            for s in SIDES:
                pad = self.sim.pad_pose(s)
                mujoco.mju_mat2Quat(self._quat, np.ascontiguousarray(pad[:3, :3]).ravel())
                w, x, y, z = self._quat.tolist()
                self.pub_pad[s].publish(self._pose.encode(sec, nsec, pad[:3, 3].tolist(), (x, y, z, w)))
        p = r.object_pose
        mujoco.mju_mat2Quat(self._quat, np.ascontiguousarray(p[:3, :3]).ravel())
        w, x, y, z = self._quat.tolist()
        self.pub_pose.publish(self._pose.encode(sec, nsec, p[:3, 3].tolist(), (x, y, z, w)))

    def destroy_node(self) -> None:
        """Log the realtime loop's period statistics, then destroy the node."""
        if self.mode == "realtime" and self._pacer.stats.steps:
            self.get_logger().info(f"realtime loop: {self.period_summary.line()}")
        super().destroy_node()


def start_posture(scene: Scene, motion: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Box pose (4, 4) and both arms' joint angles (6,) at the start of the shipped ``motion``, at rest: the IK
    branch nearest each home posture, as the planner starts its joint paths (so a plan of that motion starts
    there too)."""
    path = motion_path(motion)
    rest = ObjectMotion.at_rest(path.r(0.0), path.theta(0.0))
    box = np.eye(4)
    box[:3, :3] = rest.R[0]
    box[:3, 3] = rest.r[0]
    q = [Arm.from_setup(scene.robot(s)).ik_nearest(palm_motion(scene, s, rest).T[0], scene.robot(s).home_q)
         for s in SIDES]
    return box, q[0], q[1]


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``fake_hardware_node --ros-args -p mode:=lockstep``."""
    return run_node(FakeHardwareNode, args, executor=EventsExecutor, loop=FakeHardwareNode.spin)


if __name__ == "__main__":
    raise SystemExit(main())
