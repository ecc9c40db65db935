# Episodic policy search in one cell (deburr_env.training.episodic_search): CMA-ES over the weights of a plan
# map (deburr_env.residual.plan_map), the fitness the episode's return, every policy of a generation on the same
# new training sole of the cell. Trains with
#   deburr-train --algo cmaes --env SoleDeburrCellSevere-v3 --cell 2 --out runs/cmaes-severe-cell2
# Keys: the fields of SearchConfig. A step is one decision of the agent (action_repeat = 5 control steps).
# exploration: how far each action component moves at the start, in the task's units (mm, deg): about half the
# median miss of the privileged correction over the benchmark cells (severe: normal 5-10 mm, height 0.3-2 mm,
# tilts up to 2 deg, turns of several degrees on curves), so that the first generations already cross the root.
SoleDeburrCellSevere-v3:
  generations: 40
  max_timesteps: 300000
  popsize: 10
  eval_every: 5
  workers: 2
  exploration: {offset: 3.0, height: 0.5, tilt_tangent: 0.5, tilt_normal: 0.5, turn: 2.0}

# Typical errors are about half the severe ones (deburr_env.sim.cell_errors), and so is the exploration.
SoleDeburrCellTypical-v3:
  generations: 40
  max_timesteps: 300000
  popsize: 10
  eval_every: 5
  workers: 2
  exploration: {offset: 1.5, height: 0.25, tilt_tangent: 0.25, tilt_normal: 0.25, turn: 1.0}
