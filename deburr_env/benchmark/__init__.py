"""The planner benchmark: named planners, fixed seed suites, scores by removed-burr area and gouge."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "PLANNERS",
    "SUITES",
    "BenchPlanner",
    "Episode",
    "make_planner",
    "register_planner",
    "suite",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "PLANNERS": "registry",
    "SUITES": "suites",
    "BenchPlanner": "registry",
    "Episode": "suites",
    "make_planner": "registry",
    "register_planner": "registry",
    "suite": "suites",
})
