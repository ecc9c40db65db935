"""Named planners for the benchmark, and the decorator that adds one.

An entry is a factory returning a :class:`BenchPlanner`: the planner the env
calls at reset and, optionally, a residual policy that picks each action
(zero residual when None). New planners plug in without editing the benchmark::

    from deburr_env.benchmark import BenchPlanner, register_planner

    @register_planner("my-planner", description="what it does")
    def my_planner(arg: str | None = None) -> BenchPlanner:
        return BenchPlanner(MyPlanner())

``deburr-bench --planner my-planner`` (or ``my-planner:arg``) then runs it,
once the module that registers it is imported (``--plugin my_module``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from deburr_env.exceptions import ConfigError
from deburr_env.planning.orientation import pose_from_rotation
from deburr_env.planning.planners import OraclePlanner, PipelinePlanner, PlanningContext, PlanResult
from deburr_env.planning.toolpath import ToolPath

import numpy as np
from numpy.typing import NDArray

__all__ = ["PLANNERS", "BenchPlanner", "agent_folder", "make_planner", "register_planner"]

#: A vertical tool: TCP x against the burr tangent (the sharp side leads), z down.
R_VERTICAL = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])


@dataclass
class BenchPlanner:
    """A planner and the residual policy that runs with it.

    Attributes:
        planner: Called by the env at reset (``plan(context) -> PlanResult``).
        policy: ``policy(observation) -> action``, or None for a zero residual.
        env_kwargs: Arguments of the env the policy needs (those it was trained with).
        in_cell: The planner to run in a fixed cell instead, by level (see :func:`in_cell_task`).
    """

    planner: object
    policy: Callable[[NDArray[np.float32]], NDArray[np.float32]] | None = None
    env_kwargs: dict = field(default_factory=dict)
    #: ``level -> BenchPlanner`` for a fixed cell (``deburr-bench --cell N``): the same method in the in-cell
    #: task; None: this one, in its own task, with the cell's errors.
    in_cell: Callable[[str], BenchPlanner] | None = None


@dataclass(frozen=True)
class _Entry:
    factory: Callable[..., BenchPlanner]
    description: str


#: Registered planners: name -> entry.
PLANNERS: dict[str, _Entry] = {}


def register_planner(name: str, description: str = "") -> Callable:
    """Decorator: register ``factory(arg: str | None) -> BenchPlanner`` under ``name``."""
    def deco(factory: Callable[..., BenchPlanner]) -> Callable[..., BenchPlanner]:
        if name in PLANNERS:
            raise ConfigError(f"planner {name!r} is already registered")
        PLANNERS[name] = _Entry(factory, description)
        return factory
    return deco


def make_planner(spec: str) -> BenchPlanner:
    """Build the planner named by ``spec``, ``"name"`` or ``"name:argument"``."""
    name, _, arg = spec.partition(":")
    if name not in PLANNERS:
        raise ConfigError(f"unknown planner {name!r}; registered: {sorted(PLANNERS)}")
    return PLANNERS[name].factory(arg or None)


def in_cell_task(level: str) -> dict:
    """The in-cell task's arguments at ``level`` (``SoleDeburrCell<Level>-v3``'s, without the level): where the
    controllers and agents of a fixed cell run."""
    from deburr_env import CELL_REACH_MM, CELL_TASK_V3_KWARGS

    return dict(CELL_TASK_V3_KWARGS, max_offset_mm=CELL_REACH_MM.get(level, CELL_TASK_V3_KWARGS["max_offset_mm"]))


def in_cell_ceiling(level: str) -> dict:
    """Where the privileged correction runs in a fixed cell: the version-0 residual (every component, added to
    the planned path, no controller) with the in-cell task's reach, so that no controller stands between the
    truth and the blade."""
    from deburr_env import CELL_TASK_KWARGS

    reach = in_cell_task(level)
    return {**{k: v for k, v in CELL_TASK_KWARGS.items() if k != "uncertainty"},
            "max_offset_mm": reach["max_offset_mm"], "max_height_mm": reach["max_height_mm"]}


class _NoPlanner:
    """Plans nothing: the tool stays at home (the benchmark's zero)."""

    def plan(self, context: PlanningContext) -> PlanResult:
        empty = np.zeros((0, 4, 4))
        return PlanResult(ToolPath(empty, empty, np.zeros(0, np.int8), np.zeros(0, np.int16), context.config.dt,
                               context.config.cutting_speed_mm_s))


@register_planner("oracle", "ground truth everywhere: true outline, roots and clamps")
def _oracle(arg: str | None = None) -> BenchPlanner:
    return BenchPlanner(OraclePlanner())


@register_planner("pipeline", "the thesis' chain: learned segmenter, aware reconstruction, SDF matching")
def _pipeline(arg: str | None = None) -> BenchPlanner:
    return BenchPlanner(PipelinePlanner())


@register_planner("bbox-init", "pipeline without matching optimisation: the box initialisation only")
def _bbox_init(arg: str | None = None) -> BenchPlanner:
    from deburr_env.perception.match import MatchConfig

    return BenchPlanner(PipelinePlanner(match_config=MatchConfig(method="thesis", max_evals=1)))


@register_planner("threshold-seg", "pipeline with Otsu instead of the learned segmenter (thesis reconstruction)")
def _threshold_seg(arg: str | None = None) -> BenchPlanner:
    from deburr_env.perception.reconstruct import Reconstructor
    from deburr_env.perception.segment import OtsuSegmenter

    return BenchPlanner(PipelinePlanner(segmenter=OtsuSegmenter(), reconstructor=Reconstructor("thesis")))


@register_planner("constant-orientation", "pipeline with the tool vertical instead of the learned T'")
def _constant_orientation(arg: str | None = None) -> BenchPlanner:
    return BenchPlanner(PipelinePlanner(T_burr_tcp=pose_from_rotation(R_VERTICAL)))


@register_planner("oracle-correction", "oracle planner plus the residual that cancels the drawn cell errors "
                                      "(privileged: the ceiling of a residual agent)")
def _oracle_correction(arg: str | None = None) -> BenchPlanner:
    from deburr_env import CELL_TASK_KWARGS
    from deburr_env.residual.oracle_correction import OracleCorrection

    return BenchPlanner(OraclePlanner(), OracleCorrection(),
                        {k: v for k, v in CELL_TASK_KWARGS.items() if k != "uncertainty"},
                        lambda level: BenchPlanner(OraclePlanner(), OracleCorrection(), in_cell_ceiling(level)))


@register_planner("force-control", "oracle planner plus an admittance loop on the normal offset that holds a "
                                  "target cutting force (flange F/T sensor), learning the cell's rigid miss")
def _force_control(arg: str | None = None) -> BenchPlanner:
    from deburr_env import CELL_TASK_KWARGS
    from deburr_env.residual.force_control import ForceControl, ForceControlConfig

    config = ForceControlConfig() if arg is None else ForceControlConfig(target_force_n=float(arg))
    return BenchPlanner(OraclePlanner(), ForceControl(config),
                        {k: v for k, v in CELL_TASK_KWARGS.items() if k != "uncertainty"},
                        lambda level: BenchPlanner(OraclePlanner(), None, _with_force_config(in_cell_task(level), arg)))


def _with_force_config(kwargs: dict, arg: str | None) -> dict:
    if arg is None:
        return kwargs
    raise ConfigError(f"force-control:{arg} sets the target force of a controller the agent's action is added to; "
                      "in a fixed cell the task's own controller runs (its default target): drop the argument")


@register_planner("run-to-run", "force-control with a feed-forward map of the plan fitted from what it held on the "
                                "cell's training soles, then frozen (run-to-run:N: N soles, 8 by default; "
                                "needs --cell)")
def _run_to_run(arg: str | None = None) -> BenchPlanner:
    from deburr_env.residual.run_to_run import RunToRun

    if arg is not None and not (arg.isdigit() and 1 <= int(arg) <= 1000):
        raise ConfigError(f"run-to-run:{arg}: the argument is how many training soles it learns on, 1 to 1000")
    soles = 8 if arg is None else int(arg)

    def in_cell(level: str) -> BenchPlanner:
        return BenchPlanner(OraclePlanner(), RunToRun(soles), in_cell_task(level))

    return BenchPlanner(OraclePlanner(), RunToRun(soles), in_cell_task("typical"), in_cell)


@register_planner("lfd", "pipeline perception with the tool orientation learned from demonstration videos "
                        "(assets/weights/lfd_orientation.json, or lfd:PATH to a file deburr-lfd learn wrote)")
def _lfd(arg: str | None = None) -> BenchPlanner:
    from deburr_env.lfd.orientation import LEARNED_ORIENTATION, load_learned_orientation

    R, _ = load_learned_orientation(LEARNED_ORIENTATION if arg is None else arg)
    return BenchPlanner(PipelinePlanner(T_burr_tcp=pose_from_rotation(R)))


@register_planner("none", "plans nothing (scores zero)")
def _none(arg: str | None = None) -> BenchPlanner:
    return BenchPlanner(_NoPlanner())


@register_planner("residual", "a residual agent in the safe format: residual:NAME (shipped, agents/NAME) or "
                              "residual:PATH (a folder); planner, env arguments and normalisation from its manifest")
def _residual(arg: str | None = None) -> BenchPlanner:
    if arg is None:
        return BenchPlanner(PipelinePlanner())  # zero residual
    from deburr_env.residual.safe_agent import load_agent

    agent = load_agent(agent_folder(arg))  # refuses pickled zips: nothing in the files runs
    env_kwargs = {k: v for k, v in agent.manifest.get("env_kwargs", {}).items() if k not in ("planner", "uncertainty")}
    if env_kwargs.get("image_obs") is not None:
        raise ConfigError(f"agent {arg!r} observes images; the safe format stores state-observation agents only")
    perception = env_kwargs.pop("perception", "oracle")  # the env's default
    planner = OraclePlanner() if perception == "oracle" else PipelinePlanner()
    return BenchPlanner(planner, agent, env_kwargs)


def agent_folder(name_or_path: str):
    """The folder of a shipped agent (``agents/NAME``), of an agent at a path, or the chosen one (``best``) of a
    ``deburr-train`` run folder; ConfigError naming the shipped ones."""
    from pathlib import Path

    from deburr_env.paths import AGENTS_DIR

    path = Path(name_or_path)
    if path.is_dir() and not (path / "agent.json").is_file() and (path / "best" / "agent.json").is_file():
        return path / "best"  # a deburr-train run folder: the policy it chose (best held-out return)
    if path.exists() or len(path.parts) > 1 or path.suffix:  # a path: load_agent says what is wrong with it
        return path
    shipped = AGENTS_DIR / name_or_path
    if (shipped / "agent.json").is_file():
        return shipped
    names = sorted(p.parent.name for p in AGENTS_DIR.glob("*/agent.json"))
    raise ConfigError(f"no agent {name_or_path!r}: not a path, and the shipped agents ({AGENTS_DIR}) are {names}")
