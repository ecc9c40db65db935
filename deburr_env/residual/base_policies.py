"""Controllers an agent's action can be added to (the env's ``base_policy`` argument).

Residual policy learning (Silver et al. 2018, "Residual Policy Learning"; Johannink et al.
2019, "Residual Reinforcement Learning for Robot Control") learns a correction on top of a
hand-written controller rather than the whole action: the learner starts from the
controller's score instead of from nothing, and its exploration perturbs a working policy
instead of replacing it. With ``base_policy="force-control"`` the env applies

    a_applied = clip(a_base(o_t) + a_agent, -1, 1)

where ``a_base`` is :class:`~deburr_env.residual.force_control.ForceControl` reading the same
observation, so a zero agent scores exactly as the ``force-control`` baseline.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["BASE_POLICIES", "make_base_policy"]


def _force_control():
    from deburr_env.residual.force_control import ForceControl

    return ForceControl()


#: Name -> factory of a policy with ``on_reset(env)`` and ``__call__(observation) -> action``.
BASE_POLICIES: dict[str, Callable[[], object]] = {"force-control": _force_control}


def make_base_policy(name: str):
    """A fresh controller by name (one per env: it keeps the episode's state)."""
    return BASE_POLICIES[name]()
