# Episodic policy search in one cell (deburr_env.training.episodic_search): CMA-ES over the weights of a plan
# map (deburr_env.residual.plan_map), the fitness the episode's return, every policy of a generation on the same
# new training soles of the cell. Trains with
#   deburr-train --algo cmaes --env SoleDeburrCellSevere-v3 --cell 2 --out runs/cmaes-severe-cell2
# Keys: the fields of SearchConfig. A step is one decision of the agent (action_repeat = 5 control steps).
# exploration: how far each action component moves at the start, in the task's units (mm, deg), sized to the
# privileged correction's misses over the benchmark cells (severe: normal 5-10 mm, height 1-2 mm, tilts up to
# 2 deg, turns of several degrees on curves). The height matters most: under force-control the return is flat
# in the feed-forward height over about a millimetre (the controller absorbs it) and then jumps where the blade
# meets the root (cell 4: removal 0 % at +0.25..+1.5 mm, 58-74 % at +2 mm on three training soles), so a search
# that explores 0.5 mm sees a plateau and drifts on noise; 1.5 mm crosses it.
# soles_per_generation: every policy of a generation runs on the same 3 new training soles (its fitness the
# mean), so that one sole's quirk does not rank the generation (cell 0 with 2: its mean's removal on the val
# soles went 31 -> 17 -> 39 -> 49 -> 13 % at generations 3-15; with 3: 57, 53, 55, 55, 45 %).
# eval_every: the mean still wanders on a rugged return (cell 4: 20 % -> 64 % removal on its val soles by
# generation 10, 11 % at 15), so the val soles see it every 3 generations and best keeps the top.
SoleDeburrCellSevere-v3:
  generations: 25
  max_timesteps: 300000
  popsize: 10
  soles_per_generation: 3
  eval_every: 3
  workers: 2
  exploration: {offset: 3.0, height: 1.5, tilt_tangent: 0.5, tilt_normal: 0.5, turn: 2.0}

# Typical errors are about half the severe ones (deburr_env.sim.cell_errors), and so is the exploration.
SoleDeburrCellTypical-v3:
  generations: 25
  max_timesteps: 300000
  popsize: 10
  soles_per_generation: 2
  eval_every: 3
  workers: 2
  exploration: {offset: 1.5, height: 0.75, tilt_tangent: 0.25, tilt_normal: 0.25, turn: 1.0}
