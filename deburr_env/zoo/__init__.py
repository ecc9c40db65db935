"""The shipped hyperparameter files as Python modules, for rl-baselines3-zoo from an installed wheel.

rl_zoo3's ``--conf-file`` takes a YAML path or the name of a module with a ``hyperparams``
dict. The YAML files ship inside the package (``deburr_env/agents/hyperparams``), where a
user of the wheel would have to look for them; these modules hold the same tables by name::

    python -m rl_zoo3.train --algo sac --env SoleDeburrCell-v0 --gym-packages deburr_env \\
        --conf-file deburr_env.zoo.sac --num-threads 1

Each module reads its file when imported (``yaml.safe_load``: nothing in it runs). To copy a
file and edit it, ``deburr_env.paths.AGENTS_DIR / "hyperparams"`` is where they are.

rl_zoo3 imports ``requests`` (its ``load_from_hub``, needed by ``enjoy``) without declaring it:
the ``zoo`` extra (``pip install "sole-deburr[zoo]"``) installs both.
"""

from __future__ import annotations

__all__ = ["shipped_hyperparams"]


def shipped_hyperparams(name: str) -> dict:
    """The shipped ``agents/hyperparams/<name>.yml`` as rl_zoo3 reads it: env id -> hyperparameters."""
    from deburr_env.exceptions import ConfigError
    from deburr_env.paths import AGENTS_DIR
    from deburr_env.text_file import read_yaml

    path = AGENTS_DIR / "hyperparams" / f"{name}.yml"
    table = read_yaml(path, "hyperparameter file")
    if not isinstance(table, dict):
        raise ConfigError(f"{path} must map env ids to hyperparameters")
    return table
