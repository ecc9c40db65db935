"""The planner benchmark: named planners, fixed seed suites, scores by removed-burr area and gouge."""

from deburr_env.benchmark.registry import PLANNERS, BenchPlanner, make_planner, register_planner
from deburr_env.benchmark.suites import SUITES, Episode, suite

__all__ = ["PLANNERS", "SUITES", "BenchPlanner", "Episode", "make_planner", "register_planner", "suite"]
