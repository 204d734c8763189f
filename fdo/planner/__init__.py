"""Task execution: the model-free MPC option planner (paper Algorithm 2, Section 3.3.1)."""

from fdo.planner.config import SCORES, PlannerConfig
from fdo.planner.mpc import OptionPlanner, Plan
from fdo.planner.safety import default_kappa

__all__ = ["SCORES", "OptionPlanner", "Plan", "PlannerConfig", "default_kappa"]
