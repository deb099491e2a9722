"""Fault strings (dual_grasp.sim.faults): every form of KIND:SIDE[@T][+DURATION], every error form with
its one-line message, and the schedule's answers for stalls, one-shot faults and the from-start flags."""

from __future__ import annotations

import math

import pytest

from dual_grasp.errors import ConfigError
from dual_grasp.sim.faults import KINDS, Fault, FaultSchedule, parse_fault, parse_faults


@pytest.mark.parametrize(("spec", "kind", "side", "t", "duration"), [
    ("protective_stop:left@0.5", "protective_stop", "left", 0.5, None),
    ("program_stop:right@1", "program_stop", "right", 1.0, None),
    ("program_stop:right@-0.2", "program_stop", "right", -0.2, None),  # during the pre-squeeze
    ("kill:left@.25", "kill", "left", 0.25, None),
    ("kill:right@+2e-1", "kill", "right", 0.2, None),
    ("stall:left@0.3+0.08", "stall", "left", 0.3, 0.08),
    ("stall:left@0.3+0.08s", "stall", "left", 0.3, 0.08),
    ("stall:right@0.3+80ms", "stall", "right", 0.3, 0.08),
    ("stall:right@-0.1+1.5", "stall", "right", -0.1, 1.5),
    ("stall:left@1e+0+5ms", "stall", "left", 1.0, 0.005),
    ("pause:right@1.5+25ms", "pause", "right", 1.5, 0.025),
    ("sign:left", "sign", "left", None, None),
    ("tare_fail:right", "tare_fail", "right", None, None),
    ("frame:left", "frame", "left", None, None),
    ("  sign:right  ", "sign", "right", None, None),
])
def test_every_form(spec, kind, side, t, duration):
    f = parse_fault(spec)
    assert (f.kind, f.side) == (kind, side)
    assert f.t == (None if t is None else pytest.approx(t))
    assert f.duration == (None if duration is None else pytest.approx(duration))
    assert f.spec == spec.strip()


@pytest.mark.parametrize(("spec", "what"), [
    ("", "malformed; write KIND:SIDE[@T][+DURATION]"),
    ("stall", "malformed"),
    ("stall left@1+1", "malformed"),
    ("stall:left:1", "malformed"),
    ("explode:left@1", "unknown kind 'explode'; use one of protective_stop"),
    ("Stall:left@1+1", "unknown kind 'Stall'"),
    ("stall:middle@1+1", "unknown side 'middle'; use left or right"),
    ("sign:both", "unknown side 'both'"),
    ("sign:left@0.5", "sign acts from the start and takes no @T; write 'sign:left'"),
    ("tare_fail:right@0", "tare_fail acts from the start and takes no @T"),
    ("sign:left+80ms", "sign does not last and takes no +DURATION"),
    ("protective_stop:left", "protective_stop needs a time @T (s of plan time); write 'protective_stop:left@0.5'"),
    ("program_stop:right", "program_stop needs a time @T"),
    ("kill:left", "kill needs a time @T"),
    ("stall:left+80ms", "stall needs a time @T"),
    ("stall:left@0.5", "stall needs a +DURATION (0.08, 0.08s or 80ms); write 'stall:left@0.5+80ms'"),
    ("stall:left@soon+1", "T 'soon' is not a number of seconds"),
    ("stall:left@+1", "stall needs a +DURATION"),  # '+1' is read as T = +1 s
    ("kill:left@", "T '' is not a number"),
    ("kill:left@inf", "T 'inf' is not a number"),
    ("kill:left@nan", "T 'nan' is not a number"),
    ("stall:left@1+0", "DURATION must be > 0, got '0'"),
    ("stall:left@1+0ms", "DURATION must be > 0"),
    ("stall:left@1+-5ms", "DURATION must be > 0"),
    ("stall:left@1+", "DURATION '' is not a time; write it as 0.08, 0.08s or 80ms"),
    ("stall:left@1+80us", "DURATION '80us' is not a time"),
    ("stall:left@1+eighty", "DURATION 'eighty' is not a time"),
    ("protective_stop:left@1+80ms", "protective_stop does not last and takes no +DURATION (only stall, "
                                    "stall_wrench and pause do); write 'protective_stop:left@0.5'"),
    ("pause:left@1", "pause needs a +DURATION (0.08, 0.08s or 80ms); write 'pause:left@0.5+80ms'"),
    ("kill:right@1+0.1", "kill does not last"),
])
def test_every_error_form(spec, what):
    with pytest.raises(ConfigError) as e:
        parse_fault(spec)
    msg = str(e.value)
    assert e.value.field == "fault"
    assert msg.startswith(f"fault: {spec!r}: ")
    assert what in msg and "\n" not in msg


def test_not_a_string():
    with pytest.raises(ConfigError, match="^fault: 3: must be a string"):
        parse_fault(3)


def test_every_kind_has_a_form():
    written = {"protective_stop:left@0", "program_stop:left@0", "stall:left@0+1", "stall_wrench:left@0+1",
               "kill:left@0", "pause:left@0+1", "sign:left", "tare_fail:left", "frame:left"}
    assert {parse_fault(s).kind for s in written} == set(KINDS)


def test_parse_faults_keeps_order_and_stops_at_the_first_bad_one():
    fs = parse_faults(["sign:left", "stall:right@0.1+80ms"])
    assert [f.kind for f in fs] == ["sign", "stall"]
    assert parse_faults("kill:left@1")[0].kind == "kill"  # one string is one fault
    assert parse_faults([]) == ()
    with pytest.raises(ConfigError, match="'bad'"):
        parse_faults(["sign:left", "bad", "also bad"])


def test_schedule_stall_window():
    sch = FaultSchedule.from_specs(["stall:left@0.2+80ms"])
    assert not sch.stalled("left", 0.19999)
    assert sch.stalled("left", 0.2) and sch.stalled("left", 0.279)
    assert not sch.stalled("left", 0.28 + 1e-9)
    assert not any(sch.stalled("right", s) for s in (0.2, 0.25))
    assert sch.due("left", -math.inf, 10.0) == ()  # a stall is a window, not a one-shot fault


def test_schedule_stall_wrench_stops_only_the_wrench():
    sch = FaultSchedule.from_specs(["stall_wrench:left@0.2+80ms", "stall:right@0.2+80ms"])
    assert sch.wrench_stalled("left", 0.25) and not sch.stalled("left", 0.25)
    assert not sch.wrench_stalled("left", 0.19) and not sch.wrench_stalled("left", 0.29)
    assert sch.wrench_stalled("right", 0.25) and sch.stalled("right", 0.25)  # a stall stops the wrench too


def test_schedule_pause_stops_only_that_controller():
    sch = FaultSchedule.from_specs(["pause:left@0.2+25ms"])
    assert sch.paused("left", 0.2) and sch.paused("left", 0.224) and not sch.paused("left", 0.225 + 1e-9)
    assert not sch.paused("right", 0.21) and not sch.stalled("left", 0.21) and not sch.wrench_stalled("left", 0.21)
    assert sch.due("left", -math.inf, 10.0) == ()


def test_schedule_one_shot_faults_once_each():
    sch = FaultSchedule(["protective_stop:left@0.5", "program_stop:left@-0.1", "kill:right@0.3"])
    dt = 0.002
    seen: dict[str, list[tuple[str, float]]] = {"left": [], "right": []}
    s_prev = -math.inf
    for k in range(-100, 500):
        s = k * dt
        for side in ("left", "right"):
            seen[side] += [(f.kind, s) for f in sch.due(side, s_prev, s)]
        s_prev = s
    assert [k for k, _ in seen["left"]] == ["program_stop", "protective_stop"]
    assert seen["left"][0][1] == pytest.approx(-0.1) and seen["left"][1][1] == pytest.approx(0.5)
    assert [(k, round(s, 6)) for k, s in seen["right"]] == [("kill", 0.3)]


def test_schedule_fault_before_the_first_step_acts_at_once():
    sch = FaultSchedule(["program_stop:right@-5"])
    assert [f.kind for f in sch.due("right", -math.inf, -1.0)] == ["program_stop"]
    assert sch.due("right", -1.0, -0.998) == ()


def test_schedule_from_start_flags():
    sch = FaultSchedule(["sign:right", "sign:right", "tare_fail:left", "frame:right"])
    assert sch.wrench_sign("right") == -1.0 and sch.wrench_sign("left") == 1.0  # repeats do not flip back
    assert sch.tare_fail("left") and not sch.tare_fail("right")
    assert sch.wrong_frame("right") and not sch.wrong_frame("left")
    assert FaultSchedule().wrench_sign("left") == 1.0 and not FaultSchedule().tare_fail("left")
    assert all(isinstance(f, Fault) for f in sch.faults)


def test_schedule_rejects_a_bad_string():
    with pytest.raises(ConfigError, match="^fault: 'sign:up': unknown side"):
        FaultSchedule(["sign:up"])
