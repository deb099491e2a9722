"""Was the box held? One verdict for ``simulate``, ``analyze`` and ``demo``, from what the run measured.

The criteria (docs/recording.md, "Verdict"), each one a reason for "not held":

1. a controller aborted (AdmittanceState ABORTED) or made a fail-safe stop (STOPPING with a reason
   starting :data:`FAIL_SAFE`: a robot or the other controller failed; or, where the record lost that STOPPING,
   the HOLDING that ends it, :data:`HALTED`);
2. the box left the palms: palm-to-box motion above :data:`PALM_MOTION_MM` or :data:`PALM_MOTION_DEG`
   (palm pose from the joint states against the box pose; the elastic pads alone deflect about
   2 mm / 2° on the shipped demo, so smaller motion is not evidence of slip);
3. where ground-truth contact slip is known (``dual-grasp simulate``: contact against box), true slip
   above :data:`TRUE_SLIP_MM` or :data:`TRUE_SLIP_DEG`;
4. the friction cone with the TRUE μ (eq 12c) reached for more than :data:`CONE_RUN_S` in a row
   during the grasp window (s = 0 to the release or the end of the record). A sliding contact sits
   on the cone (its friction force cannot leave it), so "reached" is a ratio ≥ ``run.CONE_LIMIT`` (0.99);
   a contact that opened (f_N ≤ 0) counts too;
5. the controllers' states were recorded but none reached EXECUTING or a later state (:data:`EXECUTED`): the plan
   was not executed (both
   controllers refused a plan that reached them too late, and the verdict had said held);
6. a controller stopped the path on detected slip (STOPPING with a reason starting :data:`SLIP`): it judged from
   its sensors that a palm slipped, and the motion was not done (a run so stopped was counted held);
7. the record ends before the motion does (no release recorded and the last sample more than
   :data:`RECORD_SHORT` before t_e): nothing after it can be judged, and an abort or a fail-safe stop in it
   may be what was lost (a realtime recorder starved of CPU fell 7 s behind and lost everything after the
   pre-squeeze, while the controllers halted).

Criteria whose data were not recorded are named in the reasons of a held verdict ("not checked").
"""

from __future__ import annotations

from dataclasses import dataclass, field

from dual_grasp.analysis.run import RunMetrics

FAIL_SAFE = "halt: "
"""Reason prefix of a controller's fail-safe stop (``dual_grasp.control.supervisor.HALT``; analysis does not
import the control layer, test_verdict checks that the two agree)."""
HALTED = "halted: "
"""Reason prefix of the HOLDING that ends a fail-safe stop (``supervisor.HALTED``): a fault all the same, and what a
record that lost the short STOPPING state still shows."""
SLIP = "slip: "
"""Reason prefix of a controller's stop on detected slip (``supervisor.SLIP``)."""

PALM_MOTION_MM = 5.0  # mm, palm-to-box translation that the pads' deflection (~2 mm) cannot explain
PALM_MOTION_DEG = 5.0  # deg, the same for rotation (~2° of pad twist)
TRUE_SLIP_MM = 2.0  # mm, contact-against-box sliding (ground truth)
TRUE_SLIP_DEG = 1.0  # deg
CONE_RUN_S = 0.01  # s, longest tolerated stretch at the cone: 5 samples at 500 Hz, a contact transient
RECORD_SHORT = 0.1  # s, how much earlier than t_e a record may end (a recorder stopped right after s = 1)
EXECUTED = ("EXECUTING", "STOPPING", "HOLDING", "RELEASING")  # states only a controller that executed the plan reaches
EXIT_NOT_HELD = 3  # exit code of simulate / analyze / demo when the box was not held (2 = bad input)


@dataclass(frozen=True)
class Verdict:
    """Whether the box was held, and why.

    Attributes
    ----------
    held : True when no criterion failed.
    reasons : when not held, every failed criterion; when held, what was checked (and what was not).
    """

    held: bool
    reasons: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return f"box held: {'yes' if self.held else 'NO'} ({'; '.join(self.reasons)})"

    def to_dict(self) -> dict[str, object]:
        """JSON-ready dict: ``held``, ``reasons`` and the one-line ``text``."""
        return {"held": self.held, "reasons": list(self.reasons), "text": str(self)}


def judge(m: RunMetrics) -> Verdict:
    """The verdict of one run from its metrics (criteria in the module docstring).

    Parameters
    ----------
    m : the run's metrics (:func:`dual_grasp.analysis.run.compute_metrics`).

    Returns
    -------
    Verdict, the same for every caller given the same metrics.
    """
    failed: list[str] = []
    checked: list[str] = []
    aborts = [(t, side, reason) for t, side, name, reason in m.transitions if name == "ABORTED"]
    failed += [f"{side} controller aborted at t = {t:.3f} s ({reason or 'no reason given'})"
               for t, side, reason in aborts]
    halts = [(t, side, reason[len(FAIL_SAFE):]) for t, side, name, reason in m.transitions
             if name == "STOPPING" and reason.startswith(FAIL_SAFE)]
    halted = {side for _, side, _ in halts}
    halts += [(t, side, reason[len(HALTED):].split("; stopped at", 1)[0]) for t, side, name, reason in m.transitions
              if name == "HOLDING" and reason.startswith(HALTED) and side not in halted]
    failed += [f"{side} controller stopped fail-safe at t = {t:.3f} s ({reason})" for t, side, reason in halts]
    aborts += halts
    slips = [(t, side, reason) for t, side, name, reason in m.transitions
             if name == "STOPPING" and reason.startswith(SLIP)]
    failed += [f"{side} controller detected slip and stopped the path at t = {t:.3f} s ({reason})"
               for t, side, reason in slips]
    aborts += slips
    if m.transitions and not aborts and not any(name in EXECUTED for _, _, name, _ in m.transitions):
        failed.append("not judged: no controller executed the plan (no EXECUTING state or later recorded; a refused "
                      "plan is in the controllers' logs)")
    end = m.grasp_window[1]
    if not m.released and end < m.t_e - RECORD_SHORT:
        failed.append(f"not judged: the record ends at t = {end:.3f} s, before the motion's end at t_e = {m.t_e:.3f} s "
                      "(a recorder that fell behind or stopped early; see the controllers' logs)")
    if not aborts:
        checked.append("no controller abort" if m.transitions else "controller states not recorded")

    true = {k: (q.true_slip_mm, q.true_slip_deg) for k, q in m.palms.items()}
    _motion(true, (TRUE_SLIP_MM, TRUE_SLIP_DEG), "slipped on the box", "true slip", "true slip {:.2f} mm / {:.2f}°",
            None, failed, checked)

    cone = {k: q for k, q in m.palms.items() if q.cone_run_s > CONE_RUN_S}
    if cone:
        side, q = max(cone.items(), key=lambda kv: kv[1].cone_run_s)
        failed.append(f"friction cone (true μ) reached by {_sides(list(cone))}, longest {q.cone_run_s * 1e3:.0f} ms "
                      f"in a row from t = {q.cone_run_t:.3f} s ({side}; tolerated {CONE_RUN_S * 1e3:g} ms)")
    elif m.palms:
        checked.append(f"friction cone (true μ) ratio max {max(q.friction_max for q in m.palms.values()):.3f}")
    else:
        checked.append("friction cone not checked (no palm force recorded)")

    palm = {k: (q.slip_mm, q.slip_deg) for k, q in m.palms.items()}
    _motion(palm, (PALM_MOTION_MM, PALM_MOTION_DEG), "moved against the box", None,
            "palm-to-box motion {:.1f} mm / {:.1f}° (pad deflection)",
            "palm-to-box motion not checked (no object pose recorded)", failed, checked)
    return Verdict(False, failed) if failed else Verdict(True, checked)


def _motion(values: dict[str, tuple[float | None, float | None]], limits: tuple[float, float], what: str,
            kind: str | None, ok_text: str, missing: str | None, failed: list[str], checked: list[str]) -> None:
    """One motion criterion: (mm, deg) per palm against ``limits``; appends to ``failed`` or ``checked``.

    Palms without a value are left out; with none at all, ``missing`` (if given) is what was not checked."""
    known = {k: (mm, deg) for k, (mm, deg) in values.items() if mm is not None and deg is not None}
    if not known:
        if missing is not None:
            checked.append(missing)
        return
    bad = [k for k, (mm, deg) in known.items() if mm > limits[0] or deg > limits[1]]
    mm, deg = (max(v[i] for v in known.values()) for i in (0, 1))
    if bad:
        limit = f"{kind + ', ' if kind else ''}limit {limits[0]:g} mm / {limits[1]:g}°"
        failed.append(f"{_sides(bad)} {what}, up to {mm:.1f} mm / {deg:.1f}° ({limit})")
    else:
        checked.append(ok_text.format(mm, deg))


def _sides(sides: list[str]) -> str:
    return "both palms" if len(sides) == 2 else f"the {sides[0]} palm"
