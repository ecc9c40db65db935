# Where each stored result file came from, for the files written before result files named it
# themselves (deburr-bench's results.json now does). deburr-figures pages prints these beside
# each table. Paths are relative to docs/. The machine: this project's CI-class machine.
bench_v1/results.json:
  command: deburr-bench --planner oracle pipeline bbox-init threshold-seg constant-orientation none --suite dev --env-version 1 --out docs/bench_v1 --workers 2 --fresh
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-20
bench_cell_typical/results.json:
  command: deburr-bench --planner oracle force-control oracle-correction pipeline --suite dev --uncertainty typical --single-pass --out docs/bench_cell_typical --workers 2 --fresh --worst 0
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-18
bench_cell_severe/results.json:
  command: deburr-bench --planner oracle force-control oracle-correction --suite dev --uncertainty severe --single-pass --out docs/bench_cell_severe --workers 2 --fresh --worst 0
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-18
bench_cell_none/results.json:
  command: deburr-bench --planner force-control oracle-correction --suite dev --uncertainty none --single-pass --out docs/bench_cell_none --workers 2 --fresh --worst 0
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-18
bench_agents_typical/results.json:
  command: deburr-bench --planner oracle force-control residual:sac-typical residual:ppo-typical --suite test --uncertainty typical --single-pass --baseline oracle --out docs/bench_agents_typical --workers 2 --fresh --worst 0
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-16
bench_agents_fresh_typical/results.json:
  command: deburr-bench --planner oracle force-control residual:sac-typical residual:ppo-typical --seeds 850000:850200 --uncertainty typical --single-pass --baseline force-control --out docs/bench_agents_fresh_typical --worst 0
  machine: x86_64, 2 cores, 24 GiB (shared with other jobs)
  date: 2026-12-18
bench_fc_test_typical/results.json:
  command: deburr-bench --planner force-control --suite test --uncertainty typical --single-pass --out docs/bench_fc_test_typical --workers 2 --fresh --worst 0
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-18
bench_td3bc_severe/results.json:
  command: deburr-bench --planner force-control residual:runs/td3bc-oh-a0.5/best residual:runs/td3bc-oh-a0.5/agent --seeds 880000:880040 --uncertainty severe --single-pass --baseline force-control
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-18
bench_lfd/results.json:
  command: deburr-bench --planner pipeline lfd --suite dev --single-pass --out docs/bench_lfd --workers 2 --baseline pipeline --worst 0
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-16
perception_scores.json:
  command: deburr-figures perception --out docs/perception_scores.json
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-16
perception_scores_workshop.json:
  command: deburr-figures perception --data data/seg_workshop --out docs/perception_scores_workshop.json
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-16
results/perception_workshop_shipped.json:
  command: deburr-figures perception --data data/seg_workshop --out docs/results/perception_workshop_shipped.json  # test split regenerated with the 1024 px shadow map
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-19
results/perception_workshop_hard_refiner.json:
  command: deburr-figures perception --data data/seg_workshop --weights runs/seg_hard --out docs/results/perception_workshop_hard_refiner.json
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-19
results/matching_workshop_side_wall.json:
  command: deburr-figures matching --n 200 --look workshop --out docs/results/matching_workshop_side_wall.json
  machine: x86_64, 2 cores, 24 GiB (beside another job; times about twice)
  date: 2026-12-20
results/paths_toppra.json:
  command: deburr-figures paths --oracle 1000 --pipeline 200 --workers 2 --out docs/results/paths_toppra.json
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-19
results/paths_before_toppra.json:
  command: deburr-figures paths --oracle 200 --pipeline 50 --workers 2 --out docs/results/paths_before_toppra.json  # at 6d88f28, before TOPP-RA
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-19
results/paths_toppra_windows.json:
  command: deburr-figures paths --oracle 200 --pipeline 50 --workers 2 --out docs/results/paths_toppra_windows.json
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-19
noise/summary.json:
  command: deburr-figures noise --seeds 20 --workers 2 --out docs/noise --figure docs/noise/noise.png
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-16
lfd_eval.json:
  command: deburr-lfd eval --videos 3 --json docs/lfd_eval.json
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-20
results/lfd_eval_fresh.json:
  command: deburr-lfd eval --data data/lfd_fresh --videos 0 --json docs/results/lfd_eval_fresh.json  # data from deburr-lfd data --train 0 --val 0 --test 500 --test-first-seed 48000000 --out data/lfd_fresh
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-20
results/export_test_oracle/summary.json:
  command: deburr-figures export --suite test --out docs/results/export_test_oracle
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-22
results/export_test_pipeline/summary.json:
  command: deburr-figures export --suite test --perception pipeline --out docs/results/export_test_pipeline
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-19
reliability/memory_resets.json:
  command: deburr-figures env --memory-resets 500
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-18
results/task_checks.json:
  command: deburr-figures task --rank 40 --search 24 --probe 40 15 --noise agents/hyperparams/td3bc.yml
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-18
bench_dev/results.json:
  command: deburr-bench --planner oracle pipeline bbox-init threshold-seg constant-orientation none --suite dev --out runs/bench_dev_after --workers 1 --fresh
  machine: x86_64, 2 cores, 24 GiB (beside the same command at the commit before, rows compared)
  date: 2026-12-20
results/matching_plain.json:
  command: deburr-figures matching --n 200 --out docs/results/matching_plain.json
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-20
results/task_checks_v3.json:
  command: deburr-figures task --env SoleDeburrCellSevere-v3 --probe 8 8 --cell 0 1 2 3 4 --out docs/results/task_checks_v3.json; then the same with --probe 16 16 and no --cell; then with --rank 4 --cell 0 1 2 3 4
  machine: x86_64, 2 cores, 24 GiB
  date: 2026-12-22
