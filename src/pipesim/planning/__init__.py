"""Pitch planning: references ``(phi_d(t), alpha_d(t))`` that steer the rotor wheels around wall
deposits (:func:`plan_pitch`), and the independent clearance check (:func:`check_reference`,
:func:`recorded_clearance`). Pure geometry and optimisation: no plant is needed."""

from pipesim.planning.check import WheelClearance, check_reference, recorded_clearance, wheel_clearance
from pipesim.planning.geometry import WheelLayout, clearance, deposit_distance, wheel_reach
from pipesim.planning.planner import PLAN_DEFAULTS, PlanInfeasible, PlannedReference, plan_pitch

__all__ = ["plan_pitch", "PlannedReference", "PlanInfeasible", "PLAN_DEFAULTS", "check_reference",
           "recorded_clearance", "wheel_clearance", "WheelClearance", "WheelLayout", "clearance",
           "deposit_distance", "wheel_reach"]
