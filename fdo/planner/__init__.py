"""Task execution: the model-free MPC option planner (paper Algorithm 2, Section 3.3.1)."""

from fdo.planner.mpc import OptionPlanner, Plan
from fdo.planner.safety import default_kappa

__all__ = ["OptionPlanner", "Plan", "default_kappa"]
