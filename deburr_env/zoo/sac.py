"""rl_zoo3's ``--conf-file deburr_env.zoo.sac``: the shipped ``agents/hyperparams/sac.yml``."""

from deburr_env.zoo import shipped_hyperparams

#: Env id -> hyperparameters, as in the shipped file.
hyperparams = shipped_hyperparams("sac")
