"""The force- and time-optimal grasp planner (paper §3.3)."""

from dual_grasp.model.plan import Plan
from dual_grasp.planning.planner import PlanOptions, plan_grasp

__all__ = ["Plan", "PlanOptions", "plan_grasp"]
