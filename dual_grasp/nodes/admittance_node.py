"""admittance_node: one robot's admittance controller (paper §4) on the UR ROS 2 driver topics.

Subscribes ``/dual_grasp/plan`` (transient-local), ``/<side>/joint_states`` and both
``/<side>/force_torque_sensor_broadcaster/wrench``; publishes
``/<side>/forward_velocity_controller/commands`` (Float64MultiArray, 6 joint velocities) and
``/<side>/admittance/state`` (dual_grasp_msgs/AdmittanceState). All math is
:class:`dual_grasp.control.AdmittanceController`; this node converts messages only.

On a real UR10e activate the driver's ``forward_velocity_controller`` (and deactivate the
trajectory controller); set the payload (palm) and TCP (palm contact centre) on the robot so the
F/T wrench is payload-compensated and expressed about the palm centre. ``wrench_sign`` converts a
driver that publishes the wrench the tool exerts on the environment (−1) to this node's
convention, the environment on the tool (+1, docs/sim.md).

Parameters (:data:`PARAMS`, each with its unit and valid values): ``side`` ('left' | 'right'),
``scene_file`` ('' = shipped), ``gains_file`` ('' = shipped config/admittance.yaml), ``rate`` (Hz, 500),
``trigger`` ('timer' | 'joint_states'), ``watchdog`` (true), ``wrench_sign`` (+1 | −1), ``state_decimation``
(publish AdmittanceState every N-th step and on every state change; 5, i.e. 100 Hz).

State changes are logged at INFO with their reason; HOLDING means the plan has been executed. A plan
whose stamp leaves less than the gains' ``presqueeze_time`` is refused (the node stays as it was and says
why). A plan received while the plan moves the arm (EXECUTING, STOPPING), and a re-plan (``replanned_from`` in
its extras) in any state, can only take over the running plan: at its stamp without a jump if it starts there
from the running plan's state, else it is refused with one error line and the running plan (if any) goes on
(:meth:`dual_grasp.control.supervisor.Supervisor.offer`). On every way out (SIGINT, SIGTERM, an error) the node
commands zero velocity first: the UR forward velocity controller would otherwise keep the last command.

``trigger: joint_states`` (recommended with hardware, and what the simulator is run with) steps once
per joint state of its own arm, on its stamp, with the newest wrench of each arm (their ages checked
against ``stale_timeout``: two UR drivers never stamp alike): the command answers the newest reading at
once, and readings queued while this process was descheduled are taken in order, not mistaken for
silence. Its ``watchdog`` (steady 5 ms timer) aborts to zero velocity when a stream has
been silent for ``stale_timeout`` while the controller is active; it judges only when its own previous
tick was on time. Set ``watchdog: false`` for the lockstep simulator, which waits for the controllers
and pauses (its sim time is the only clock). ``trigger: timer`` steps on a ``rate`` timer of the node's
clock with the newest inputs; there a stall of this process longer than ``stale_timeout`` reads as a
stale input and aborts.

The node is named ``admittance_node``; run two with distinct names (the demo uses
``admittance_left``/``admittance_right``: ``--ros-args -r __node:=admittance_left``, or ``name=`` in
Python), and key their ``--params-file`` sections by those names.

Joint states and wrenches are subscribed raw and the command published as bytes through
:mod:`dual_grasp.nodes.cdr` (no per-step message objects: the lockstep budget; README, "What the nodes
do per 2 ms step").
"""

from __future__ import annotations

import math
import struct
import time
from collections.abc import Sequence

import numpy as np
from dual_grasp_msgs.msg import AdmittanceState, GraspPlan
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Float64MultiArray
from std_srvs.srv import Trigger

from dual_grasp.control import AdmittanceController, Peers, State, load_gains
from dual_grasp.control.supervisor import MOVING, Unanswered
from dual_grasp.errors import DualGraspError
from dual_grasp.model.kinematics import Arm
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.nodes import cdr
from dual_grasp.nodes._runner import freeze_heap, run_node
from dual_grasp.nodes.convert import joint_names, plan_from_cdr, seconds
from dual_grasp.nodes.interfaces import (
    LATCHED_QOS,
    PLAN_QOS,
    PLAN_TOPIC,
    command_topic,
    driver_service,
    joint_states_topic,
    program_running_topic,
    speed_scaling_topic,
    state_topic,
    wrench_topic,
)
from dual_grasp.nodes.params import NodeParam, declare

WATCHDOG_PERIOD = 0.005  # s, steady clock
MATCH_WAIT = 1.0  # s a node that fails while starting waits for the driver's command subscription to send zero velocity
NODE_NAME = "admittance_node"
# s a plan may take from the pre-squeeze and still be taken: the first reading of a simulator comes one step
# after it starts its clock, and a plan stamped exactly one pre-squeeze ahead arrives a little later
START_TOLERANCE = 0.05
# s, how much older than a joint state each arm's newest wrench may be for the step on it to go ahead: one
# 2 ms cycle of the other arm (its phase is anything in [0, 2) ms) plus the stamp gap and jitter
WRENCH_WAIT = 0.0025
PARAMS = (
    NodeParam("side", "left", "the arm this controller drives", choices=SIDES),
    NodeParam("scene_file", "", "scene YAML file; '' = the shipped config/scene.yaml"),
    NodeParam("gains_file", "", "admittance gains YAML file; '' = the shipped config/admittance.yaml"),
    NodeParam("rate", 500.0, "step rate with trigger 'timer'", "Hz", low=1.0, high=2000.0),
    NodeParam("trigger", "timer", "step on a timer of the node's clock, or on each joint state (use with hardware)",
              choices=("timer", "joint_states")),
    NodeParam("watchdog", True, "with trigger 'joint_states': abort when a stream is silent for stale_timeout"),
    NodeParam("wrench_sign", 1.0, "+1: the wrench is the environment on the tool; -1: the tool on the environment",
              choices=(1.0, -1.0)),
    NodeParam("state_decimation", 5, "publish AdmittanceState every N-th step (and on every state change)",
              low=1, high=500),
    NodeParam("wrench_frame", "tool0_controller", "frame_id each wrench must carry after its arm's '<side>_' "
              "(UR driver >= 3.8.0: tool0_controller; the ideal fake hardware: palm)"),
    NodeParam("supervise", True, "watch both drivers' robot_program_running and speed_scaling and the other "
              "controller's state; a fault stops both arms keeping the squeeze"),
)


class AdmittanceNode(Node):
    """Thin ROS adapter around one :class:`AdmittanceController`."""

    NODE_NAME = NODE_NAME

    def __init__(self, parameter_overrides: list[Parameter] | None = None, name: str = NODE_NAME) -> None:
        super().__init__(name, parameter_overrides=parameter_overrides)
        v = declare(self, PARAMS)
        side, trigger, rate = str(v["side"]), str(v["trigger"]), float(v["rate"])
        self.wrench_sign = float(v["wrench_sign"])
        self._decimation = int(v["state_decimation"])
        scene_file, gains_file, watchdog = str(v["scene_file"]), str(v["gains_file"]), bool(v["watchdog"])
        self.side = side
        self.other = "right" if side == "left" else "left"
        self.pub_cmd = self.create_publisher(Float64MultiArray, command_topic(side), 10)
        try:
            scene = load_scene(scene_file or None)
            self.ctrl = AdmittanceController(side, scene, Arm.from_setup(scene.robot(side)),
                                             load_gains(gains_file or None),
                                             partner_arm=Arm.from_setup(scene.robot(self.other)))
        except Exception:  # a rejected file after the command publisher exists: the arm gets zero velocity first
            end = time.monotonic() + MATCH_WAIT  # a new publisher's messages reach only subscribers matched already
            while self.pub_cmd.get_subscription_count() == 0 and time.monotonic() < end:
                time.sleep(0.01)
            self._publish_zero()
            raise
        self._frames = {s: f"{s}_{v['wrench_frame']}" for s in SIDES}
        self._frame_bytes = {s: self._frames[s].encode() + b"\0" for s in SIDES}
        self._supervise = bool(v["supervise"])
        self._running = dict.fromkeys(SIDES, True)  # robot_program_running; True until a driver says otherwise
        self._scaling = dict.fromkeys(SIDES, 1.0)
        self._partner: tuple[State, str, float] | None = None  # the other controller's state, reason, stamp (s)
        self._unanswered = Unanswered()  # the other arm's readings its controller has not answered
        self._partner_q: tuple[np.ndarray, float] | None = None  # the other arm's newest joint angles, stamp
        self._partner_qd: np.ndarray | None = None
        self.dt = 1.0 / rate
        self._names = joint_names(side)
        self._index: tuple[tuple[str, ...], list[int] | None] = ((), None)  # names of the last message -> ours
        self.commands_published = 0  # commands published
        self.states_published = 0
        self._last_state = -1
        self._q: np.ndarray | None = None
        self._t_q = -np.inf
        self._wrench = {s: np.full(6, np.nan) for s in SIDES}
        self._t_w = {s: -np.inf for s in SIDES}
        self._t_stepped = -np.inf
        self._t_last, self._wall_last = -math.inf, -math.inf  # the last step's time and its steady time (s)
        self._rx = {"joint state": -math.inf, "left wrench": -math.inf, "right wrench": -math.inf}  # steady s
        self._t_watch = -math.inf
        self._pending: tuple[Plan, float] | None = None  # a received plan and its start (s), not yet judged
        self._switches = 0  # re-plans switched to in this run, as logged
        self.refused: list[str] = []  # why each re-plan was refused, oldest first
        self.pub_state = self.create_publisher(AdmittanceState, state_topic(side), 10)
        self._zero = self.create_client(Trigger, driver_service(side, "zero_ftsensor"))
        self._stop_clients = [self.create_client(Trigger, driver_service(self.other, name))
                              for name in ("hand_back_control", "stop")]
        if self._supervise:
            for s in SIDES:
                self.create_subscription(Bool, program_running_topic(s),
                                         lambda m, s=s: self._running.__setitem__(s, bool(m.data)), LATCHED_QOS)
                self.create_subscription(Float64, speed_scaling_topic(s),
                                         lambda m, s=s: self._scaling.__setitem__(s, float(m.data)), 10)
            self.create_subscription(AdmittanceState, state_topic(self.other), self._on_partner_state, 10)
            # the other controller's commands, every step: its heartbeat (its state comes every state_decimation)
            self.create_subscription(Float64MultiArray, command_topic(self.other), self._on_partner_command, 10,
                                     raw=True)
            self.create_subscription(JointState, joint_states_topic(self.other), self._on_partner_joints,
                                     qos_profile_sensor_data, raw=True)
        self.create_subscription(GraspPlan, PLAN_TOPIC, self._on_plan, PLAN_QOS, raw=True)
        self.create_subscription(JointState, joint_states_topic(side), self._on_joints, qos_profile_sensor_data,
                                 raw=True)
        for s in SIDES:
            self.create_subscription(WrenchStamped, wrench_topic(s),
                                     lambda data, s=s: self._on_wrench(s, data), qos_profile_sensor_data, raw=True)
        self._step_on_joints = trigger == "joint_states"
        if not self._step_on_joints:
            self.create_timer(self.dt, self._on_timer)
        elif watchdog:
            self.create_timer(WATCHDOG_PERIOD, self._on_watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._state = AdmittanceState()
        self._state.side = side
        self._state.header.frame_id = "world"

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_plan(self, data: bytes) -> None:
        try:
            self._pending = plan_from_cdr(data)
        except DualGraspError as exc:
            self.get_logger().error(f"plan rejected, previous plan kept: {exc}")
            return
        if not self._step_on_joints:  # the node's clock is the controller's: judge the start now
            self._take_plan(self._now())

    def _take_plan(self, t: float) -> None:
        """Load the pending plan if its start leaves the pre-squeeze time at ``t`` (s, the controller's clock).

        Stepping on the hardware's stamps, this runs at the first reading after the plan came: before it
        the hardware's clock is unknown (the simulator only starts it when it has the plan too)."""
        plan, t_start = self._pending
        self._pending = None
        # a plan while the box moves can only take over at its stamp, without a jump; a re-plan starts moving, so it
        # can only take over a running plan (loaded as a fresh one it would start from rest where the box is not)
        if self.ctrl.state in MOVING or "replanned_from" in plan.extras:
            refused = self.ctrl.offer_plan(plan, t_start, t)
            if refused:
                self.refused.append(refused)
                self.get_logger().error(f"re-plan refused at t = {t:.3f} s, the running plan goes on: {refused}")
            else:
                freeze_heap()
                self.get_logger().info(f"re-plan {plan.motion!r} accepted at t = {t:.3f} s: switching at its stamp "
                                       f"t = {t_start:.3f} s")
            return
        lead, presqueeze = t_start - t, self.ctrl.gains.presqueeze_time
        if lead < presqueeze - START_TOLERANCE and not self.ctrl.active:
            self.get_logger().error(
                f"plan refused, staying {self.ctrl.state.name}: it starts in {lead:.2f} s, less than the "
                f"{presqueeze:g} s pre-squeeze (presqueeze_time of the gains); request it with start_delay >= "
                f"{presqueeze:g} s")
            return
        self.ctrl.load_plan(plan, t_start)
        freeze_heap()  # the plan's reference lives as long as the run: keep it out of the collector's full passes
        self.get_logger().info(f"plan {plan.motion!r} loaded at t = {t:.3f} s: pre-squeeze from "
                               f"t = {t_start - presqueeze:.3f} s, s = 0 at t = {t_start:.3f} s")
        self._zero_sensor()

    def _zero_sensor(self) -> None:
        """The driver's zero_ftsensor on this arm, palms at rest on the box before the pre-squeeze: it removes the
        sensor's offset (up to the 5.5 N accuracy of a UR10e) and the tool's load."""
        if not self._zero.service_is_ready():
            self.get_logger().warning(f"no {self._zero.srv_name} service: the {self.side} F/T readings keep the "
                                      "sensor's offset (start the driver's io_and_status_controller)")
            return

        def answered(future: Future) -> None:
            resp = future.result()
            if resp is not None and resp.success:
                self.get_logger().info(f"{self.side} F/T sensor zeroed ({resp.message})")
            else:
                self.get_logger().warning(f"{self._zero.srv_name} failed ({resp.message if resp else 'no answer'}): "
                                          f"the {self.side} F/T readings keep the sensor's offset")

        self._zero.call_async(Trigger.Request()).add_done_callback(answered)

    def _publish_zero(self) -> None:
        for _ in range(3):  # reliable, but a late joiner or a full queue must not keep the last velocity
            self.pub_cmd.publish(cdr.encode_float64_array([0.0] * 6))

    def stop_robot(self, _executor: object = None) -> None:
        """Zero velocity to this arm (every exit path of the node): the UR forward velocity controller holds the
        last command it got, so a process that ends without this leaves the arm moving."""
        if self.ctrl.active:
            self.ctrl.abort("node shutting down")
        self._publish_zero()
        self.get_logger().info("zero velocity commanded (node shutting down)")

    def _on_partner_state(self, msg: AdmittanceState) -> None:
        self._partner = (State(msg.state), msg.reason, seconds(msg.header.stamp))
        self._unanswered.answered()

    def _on_partner_command(self, _data: bytes) -> None:
        self._unanswered.answered()

    def _on_partner_joints(self, data: bytes) -> None:
        """The other arm's joint angles, and their rate from the previous ones (a fail-safe stop follows them)."""
        try:
            t_ns, names, pos = cdr.decode_joint_state(data)
            q = np.array([pos[names.index(n)] for n in joint_names(self.other)])
        except (ValueError, IndexError, struct.error, UnicodeDecodeError):
            return
        self._unanswered.reading(time.monotonic())
        t = t_ns * 1e-9
        if self._partner_q is not None and t > self._partner_q[1]:
            self._partner_qd = (q - self._partner_q[0]) / (t - self._partner_q[1])
        self._partner_q = (q, t)

    def _peers(self, t: float) -> Peers | None:
        """What the controller knows at time t (s) of both drivers and of the other controller."""
        if not self._supervise:
            return None
        partner = self._partner
        # the other controller's silence against its own arm's readings, both as received here (Unanswered)
        age = math.inf if partner is None else min(t - partner[2], self._unanswered.age)
        fresh = self._partner_q is not None and t - self._partner_q[1] <= self.ctrl.gains.stale_timeout
        return Peers(program_running=(self._running["left"], self._running["right"]),
                     speed_scaling=(self._scaling["left"], self._scaling["right"]),
                     partner_state=None if partner is None else partner[0],
                     partner_reason="" if partner is None else partner[1],
                     partner_age=age,
                     partner_q=self._partner_q[0] if fresh else None, partner_qd=self._partner_qd if fresh else None)

    def _stop_partner(self) -> None:
        """The other controller is silent (its process died): its arm keeps its last command, so stop it through
        its driver, hand_back_control first, the dashboard's stop if that is not served."""
        for client in self._stop_clients:
            if client.service_is_ready():
                client.call_async(Trigger.Request())
                self.get_logger().error(f"{self.other} controller silent: called {client.srv_name} to stop its arm")
                return
        self.get_logger().error(f"{self.other} controller silent and neither {self._stop_clients[0].srv_name} nor "
                                f"{self._stop_clients[1].srv_name} is served: stop the {self.other} arm by hand")

    def _on_joints(self, data: bytes) -> None:
        try:
            t_ns, names, pos = cdr.decode_joint_state(data)
            if names != self._index[0]:
                self._index = (names, [names.index(n) for n in self._names] if set(self._names) <= set(names)
                               else None)
            idx = self._index[1]
            self._q = np.array([pos[i] for i in idx]) if idx is not None else np.full(6, np.nan)
        except (ValueError, IndexError, struct.error, UnicodeDecodeError):
            t_ns, self._q = 0, np.full(6, np.nan)
        self._rx["joint state"] = time.monotonic()
        if self._step_on_joints:  # the hardware's stamps are the clock
            self._t_q = t_ns * 1e-9
            self._step_on_joint_state()
        else:
            self._t_q = self._now()

    def _on_wrench(self, side: str, data: bytes) -> None:
        try:
            t_ns, w = cdr.decode_wrench_stamped(data)
            self._wrench[side] = self.wrench_sign * np.array(w)
        except (ValueError, struct.error):
            t_ns, self._wrench[side] = 0, np.full(6, np.nan)
        expected = self._frame_bytes[side]  # header.frame_id: u32 length (with the NUL) at byte 12, then the text
        if data[16:16 + len(expected)] != expected or data[12:16] != struct.pack("<I", len(expected)):
            n = struct.unpack_from("<I", data, 12)[0] if len(data) >= 16 else 0
            frame = data[16:16 + max(n - 1, 0)].decode(errors="replace")
            self.ctrl.check_frame(side, frame, self._frames[side],
                                  self._t_last if math.isfinite(self._t_last) else None)
        self._rx[f"{side} wrench"] = time.monotonic()
        self._t_w[side] = t_ns * 1e-9 if self._step_on_joints else self._now()
        if self._step_on_joints:  # a step that waited for this wrench
            self._step_on_joint_state()

    def _step_on_joint_state(self) -> None:
        """trigger joint_states: one step per new joint state of this arm, on its stamp, with the newest wrench
        of each arm. Two drivers never stamp alike (each broadcaster stamps with its own now(), each arm has
        its own cycle), so stamps are not matched: the step waits only until each arm's newest wrench is at
        most ``WRENCH_WAIT`` older than the joint state (the other arm's cycle may end up to a period later, and
        topics are not ordered against each other), and is taken as soon as it is; a wrench that does not come
        ends in the silence watchdog. A joint state re-sent with the stamp already stepped on is not stepped."""
        t = self._t_q
        if t == self._t_stepped or any(t - self._t_w[s] > WRENCH_WAIT for s in SIDES):
            return
        self._t_stepped = t
        self._on_timer(t)

    def _on_watchdog(self) -> None:
        """trigger joint_states: a stream silent for ``stale_timeout`` while active -> the fail-safe halt, blind
        until the stream returns (``AdmittanceController.lose_inputs``; not moving: ABORTED, zero velocity).

        Judged only when the previous tick was on time (≤ 2 periods ago), and a late tick's delay left out of every
        stream's silence: right after this process was descheduled the readings are waiting in the queue, not
        missing, and the executor may take a backlog of one stream before the next (a 30 ms pause of this process
        read as its own wrench silent for 35 ms and started a blind halt, 72 N). Silence around such stalls still
        adds up, so a dead stream is found however often this process stalls."""
        now = time.monotonic()
        late = now - self._t_watch - WATCHDOG_PERIOD
        on_time = late <= WATCHDOG_PERIOD
        if not on_time and math.isfinite(late):
            self._rx = {name: t_rx + late for name, t_rx in self._rx.items()}
        self._t_watch = now
        # on the readings' clock: the last step's time + the steady time since (a step has run whenever the
        # controller is active or braking, so both are finite)
        t = self._t_last + now - self._wall_last
        if self.ctrl.braking(t) and now - self._wall_last > WATCHDOG_PERIOD:
            self._on_timer(t)  # no steps (own arm's joint states silent): the blind halt's commands come from here
            return
        if not on_time or not self.ctrl.active:
            return
        name, t_rx = min(self._rx.items(), key=lambda kv: kv[1])
        silence = now - t_rx
        limit = self.ctrl.gains.stale_timeout
        if silence > limit:
            self.ctrl.lose_inputs(t, f"{name} silent for {silence * 1e3:.1f} ms (limit {limit * 1e3:.0f} ms)")
            self._on_timer(t)  # the blind halt starts, its state published

    def _on_timer(self, t: float | None = None) -> None:
        t = self._now() if t is None else t
        self._t_last, self._wall_last = t, time.monotonic()
        if self._pending is not None:
            self._take_plan(t)
        q = self._q if self._q is not None else np.full(6, np.nan)
        cmd = self.ctrl.step(t, q, self._wrench["left"], self._wrench["right"], None,
                             (self._t_q, self._t_w["left"], self._t_w["right"]), self._peers(t))
        if cmd.stop_partner:
            self._stop_partner()
        if len(self.ctrl.switched_at) != self._switches:  # a switch this step (a load empties the list)
            self._switches = len(self.ctrl.switched_at)
            self.get_logger().info(f"EXECUTING at t = {t:.3f} s: {cmd.reason}")
        for note in self.ctrl.notes:
            self.get_logger().warning(note)
        self.ctrl.notes.clear()
        qd = cmd.qd.tolist()
        self.pub_cmd.publish(cdr.encode_float64_array(qd))
        self.commands_published += 1
        changed = int(cmd.state) != self._last_state
        if not changed and self.commands_published % self._decimation:
            return
        self._last_state = int(cmd.state)
        if changed:
            self._log_transition(State(cmd.state), cmd.reason, t)
        st = self._state
        st.header.stamp.sec, st.header.stamp.nanosec = cdr.split_ns(round(t * 1e9))
        st.state = int(cmd.state)
        st.state_name = State(cmd.state).name
        st.reason = cmd.reason
        st.commanded_qd = qd
        d = cmd.diagnostics
        if d is not None:
            st.s = float(d.s)
            st.f_p_desired = float(d.f_p_desired)
            st.f_p_estimated = float(d.f_p_estimated)
            _wrench(st.internal_wrench_desired, d.h_pd)
            _wrench(st.internal_wrench_estimated, d.h_p)
            st.f_n_left = float(d.f_n_left)
            st.f_n_right = float(d.f_n_right)
            _vec(st.pose_offset_position, d.pose_offset_position)
            _vec(st.pose_offset_rotation, d.pose_offset_rotation)
            _vec(st.commanded_twist.linear, d.commanded_twist[:3])
            _vec(st.commanded_twist.angular, d.commanded_twist[3:])
            st.friction_ratio = float(min(d.friction_ratio, 1e9))
            st.slip_detected = bool(d.slip_detected)
        self.pub_state.publish(st)
        self.states_published += 1


    def _log_transition(self, state: State, reason: str, t: float) -> None:
        done = ("; the plan is executed: stop the recorder now, then the controllers (Ctrl-C)"
                if state is State.HOLDING else "")
        self.get_logger().info(f"{state.name} at t = {t:.3f} s" + (f": {reason}" if reason else "") + done)


def _vec(v, a: np.ndarray) -> None:
    v.x, v.y, v.z = float(a[0]), float(a[1]), float(a[2])


def _wrench(w, a: np.ndarray) -> None:
    _vec(w.force, a[:3])
    _vec(w.torque, a[3:])


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``admittance_node --ros-args -p side:=left``."""
    return run_node(AdmittanceNode, args, executor=EventsExecutor, on_stop=AdmittanceNode.stop_robot)


if __name__ == "__main__":
    raise SystemExit(main())
