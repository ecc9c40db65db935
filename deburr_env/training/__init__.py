"""Training residual agents: rl-baselines3-zoo hyperparameter files, held-out evaluation, checkpoints, curves.

``deburr-train`` (``deburr_env/tools/train.py``) is the thin entry point; the shipped agents and
their hyperparameters live in the repository's top-level ``agents/``.
"""
