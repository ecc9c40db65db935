"""``deburr-bench``: score planners on a fixed seed suite by removed-burr area and gouge.

    deburr-bench --planner oracle pipeline --suite dev --out runs/bench --workers 2
    deburr-bench --planner oracle pipeline --suite test --backend ray [--address auto]

Writes into ``--out``: ``rows.jsonl`` (each episode's row as soon as it
finishes: a run that stops resumes from it when given the same ``--out``;
an episode that raises becomes a row with its error, the run goes on and
exits non-zero at the end), ``results.json`` (one row per episode: planner, seed,
family, side, lighting and the end-of-episode scores; a summary per planner
with means and 95 % confidence intervals), ``results.md`` (the leaderboard),
``scores.png`` (score distributions per planner) and ``worst.png`` (the worst
episodes with their pipeline stages). Same suite and planner, same numbers.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
from pathlib import Path

from deburr_env.benchmark.compare import paired_differences
from deburr_env.benchmark.episode_task import _env_for, _task, _worker_init, error_row, run_episode
from deburr_env.benchmark.report import SCORE_KEYS, leaderboard, results_markdown, summarise
from deburr_env.benchmark.rows_file import ROWS_FILE, RowsFile
from deburr_env.benchmark.suites import SUITES, Episode, suite
from deburr_env.provenance import provenance
from deburr_env.results.record import command_line, provenance_fields
from deburr_env.sim.cell_errors import UNCERTAINTY_LEVELS, cell_error_config

__all__ = ["ROWS_FILE", "SCORE_KEYS", "error_row", "leaderboard", "main", "run_benchmark", "run_episode", "summarise"]


def run_benchmark(planners: list[str], suite_name: str, workers: int = 1, plugins: tuple[str, ...] = (),
                  progress: bool = True, rows_path: Path | None = None, uncertainty: str = "none",
                  reclamp: bool = True, look: str = "plain", backend: str = "local",
                  address: str | None = None, fresh: bool = False, version: int = 0,
                  cell: int | None = None) -> list[dict]:
    """Every episode of the suite with every planner, in a cell with errors ``uncertainty`` (a level of
    :data:`~deburr_env.sim.cell_errors.UNCERTAINTY_LEVELS`); rows sorted by planner, then seed.
    ``reclamp`` False keeps one pass (no second clamping); ``look`` ``"workshop"`` draws the workshop look;
    ``version`` 1 or 2 runs ``SoleDeburr-v1``'s or ``-v2``'s arguments (their look is the workshop one).
    ``cell``: a fixed cell (:mod:`~deburr_env.sim.cells`), whose errors hold for every sole; the controllers and
    agents run in the in-cell task (``SoleDeburrCell<Level>-v3``), and rows record the cell and whether the sole
    was beyond reach.

    ``backend`` ``"local"`` runs ``workers`` processes here; ``"ray"`` runs each episode as a Ray task
    (:mod:`~deburr_env.benchmark.ray_backend`) on the cluster at ``address``, or on a local Ray of
    ``workers`` CPUs when ``address`` is None. The rows are the same.

    With ``rows_path``, each finished episode's row is appended there at once, and the
    episodes already there (from an interrupted run) are not run again, unless ``fresh``
    (:class:`~deburr_env.benchmark.rows_file.RowsFile`: one run at a time, rows of these settings
    and assets only). An episode that raises becomes a row whose ``failure`` starts with
    ``"error:"``; the others go on. Every row records the package version and the assets' sha256.
    """
    from deburr_env.benchmark.registry import make_planner
    from deburr_env.exceptions import ConfigError

    if backend not in ("local", "ray"):
        raise ConfigError(f"backend {backend!r} is not 'local' or 'ray'")
    if address is not None and backend != "ray":
        raise ConfigError("an address is for the Ray backend: give --backend ray with --address")
    if backend == "ray":
        from deburr_env.benchmark.ray_backend import import_ray

        import_ray()  # says how to install it, before any episode
    for module in plugins:
        importlib.import_module(module)
    for spec in planners:
        make_planner(spec)  # raises with the registered names, or on an agent that does not load
    cell_error_config(uncertainty)  # a level name, checked before any episode runs
    if cell is not None:
        from deburr_env.sim.cell_errors import check_cell

        check_cell(cell)
        if uncertainty == "none":
            raise ConfigError("a cell holds errors: give --uncertainty typical or severe with --cell")
    if look not in ("plain", "workshop"):
        raise ConfigError(f"look {look!r} is not 'plain' or 'workshop'")
    if version not in (0, 1, 2):
        raise ConfigError(f"version {version!r} is not 0, 1 or 2 (SoleDeburr-v0, -v1 or -v2)")
    if version >= 1:
        look = "workshop"  # v1's and v2's own
    if rows_path is None:
        return _run_tasks(planners, suite_name, workers, plugins, progress, None, uncertainty, reclamp, look,
                          backend, address, version, cell)
    expect = {"suite": suite_name, "uncertainty": uncertainty, "reclamp": reclamp, "look": look,
              "env_version": version, "cell": cell}
    # Rows without a key come from earlier versions: no errors, one pass, the plain look, v0, no fixed cell.
    with RowsFile(rows_path, expect, defaults={"uncertainty": "none", "reclamp": False, "look": "plain",
                                               "env_version": 0, "cell": None}) as file:
        if fresh:
            file.drop()
        return _run_tasks(planners, suite_name, workers, plugins, progress, file, uncertainty, reclamp, look,
                          backend, address, version, cell)


def _run_tasks(planners: list[str], suite_name: str, workers: int, plugins: tuple[str, ...], progress: bool,
               file: RowsFile | None, uncertainty: str, reclamp: bool, look: str, backend: str,
               address: str | None, version: int = 0, cell: int | None = None) -> list[dict]:
    from tqdm import tqdm

    done: dict[tuple[str, int], dict] = {}
    for row in file.read() if file is not None else ():
        if not row["failure"].startswith("error"):  # errors run again
            done[(row["planner"], row["seed"])] = row
    tasks = [(spec, ep, tuple(plugins), suite_name, uncertainty, reclamp, look, version, cell) for spec in planners
             for ep in suite(suite_name) if (spec, ep.seed) not in done]
    bar = tqdm(total=len(tasks), desc=f"{suite_name}", disable=not progress)
    rows = [r for r in done.values() if r["planner"] in planners]
    stamp = provenance()

    def finished(row: dict) -> None:
        row.update(stamp)
        rows.append(row)
        if file is not None:
            file.append(row)
        bar.update()

    try:
        if backend == "ray":
            from deburr_env.benchmark.ray_backend import ray_rows

            for row in ray_rows(tasks, address, workers if workers > 1 else None):
                finished(row)
        elif workers <= 1:
            for t in tasks:
                finished(_task(t))
        else:
            import multiprocessing as mp

            with mp.get_context("forkserver").Pool(workers, initializer=_worker_init) as pool:
                for row in pool.imap_unordered(_task, tasks):
                    finished(row)
    finally:
        bar.close()
    order = {spec: i for i, spec in enumerate(planners)}
    return sorted(rows, key=lambda r: (order[r["planner"]], r["seed"]))


def _figures(rows: list[dict], out: Path, worst: int, plugins: tuple[str, ...]) -> None:
    if not rows:
        return  # every episode raised: nothing to draw
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    specs = list(dict.fromkeys(r["planner"] for r in rows))
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for ax, (key, scale, label) in zip(axes, (("removed_burr_fraction", 100, "removed burr [%]"),
                                              ("gouge_mm2", 1, "gouge [mm²]"), ("path_error_mm", 1,
                                                                                "path error [mm]"))):
        ax.boxplot([[r[key] * scale for r in rows if r["planner"] == s] for s in specs], showmeans=True)
        ax.set_xticks(range(1, len(specs) + 1), specs, rotation=20)
        ax.set_title(label)
    fig.tight_layout()
    fig.savefig(out / "scores.png", dpi=80)
    plt.close(fig)
    if worst <= 0:
        return
    from deburr_env.viz import stages_axes

    bad = sorted(rows, key=lambda r: r["removed_burr_fraction"])[:worst]
    fig, axes = plt.subplots(1, len(bad), figsize=(5 * len(bad), 4), squeeze=False)
    for ax, r in zip(axes[0], bad):
        env, _ = _env_for(r["planner"], r.get("uncertainty", "none"), bool(r.get("reclamp", False)),
                          r.get("look", "plain"), int(r.get("env_version", 0)), r.get("cell"))
        ep = Episode(r["seed"], r["family"], r["side"], r["lighting"])
        env.reset(seed=ep.seed, options=ep.options)
        stages_axes(env, ax)
        ax.set_title(f"{r['planner']} seed {r['seed']}: {100 * r['removed_burr_fraction']:.0f} % removed", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "worst.png", dpi=80)
    plt.close(fig)


def build_parser():
    from deburr_env.cli import make_parser

    parser = make_parser("deburr-bench", __doc__)
    parser.add_argument("--planner", nargs="+", action="extend", default=None, metavar="NAME[:ARG]",
                        help="planners to score, registered by name (see --list) or name:argument; "
                             "repeat the option or list several (default: pipeline)")
    parser.add_argument("--suite", dest="suite_given", default=None, metavar="NAME",
                        help=f"fixed seed suite: {', '.join(sorted(SUITES))} (default: smoke), or a cell's soles "
                             "cellN-val, cellN-test (default with --cell N: cellN-test)")
    parser.add_argument("--seeds", default=None, metavar="START:STOP",
                        help="episodes of seeds START to STOP-1 instead of a suite (at most 100 000 episodes, "
                             "seeds up to 2^63 - 1; families, sides and lights cycle as in the suites); keep them "
                             "outside every suite (700000-730049) for held-out scores")
    parser.add_argument("--uncertainty", default="none", choices=sorted(UNCERTAINTY_LEVELS),
                        help="errors of the cell, drawn per episode (none: the thesis reproduction)")
    parser.add_argument("--single-pass", action="store_true",
                        help="no second clamping: one pass, the burr under the clamps stays (the scores before it)")
    parser.add_argument("--look", default=None, choices=["plain", "workshop"],
                        help="plain: the thesis reproduction's renders (v0's default); workshop: sole colours, "
                             "shadows, clutter, sensor effects (deburr_env.sim.look; v1's)")
    parser.add_argument("--env-version", type=int, default=0, choices=[0, 1, 2],
                        help="0: SoleDeburr-v0's arguments (with --look); 1: SoleDeburr-v1's (the workshop look, "
                             "one home image per placement: deburr_env.NEXT_VERSION_KWARGS); 2: SoleDeburr-v2's (v1's, "
                             "the refiner on fixed sizes and the clamp rings fitted)")
    parser.add_argument("--cell", type=int, default=None, metavar="N",
                        help="a fixed cell (deburr_env.sim.cells): its errors hold for every sole, the controllers and "
                             "agents run in the in-cell task, and the suite is the cell's test soles (cellN-test) "
                             "unless --seeds or --suite cellN-val says otherwise; needs --uncertainty typical or "
                             "severe")
    parser.add_argument("--out", type=Path, default=Path("runs/bench"), help="output folder")
    parser.add_argument("--workers", type=int, default=1,
                        help=f"processes (this machine: {os.cpu_count()} cores); with --backend ray and no "
                             "--address, the local Ray's CPUs (1: all of them)")
    parser.add_argument("--backend", default="local", choices=["local", "ray"],
                        help="local: --workers processes on this machine; ray: one Ray task an episode "
                             "(pip install 'sole-deburr[ray]'), rows identical")
    parser.add_argument("--address", default=None,
                        help="with --backend ray: a running Ray cluster (auto, HOST:6379, ray://HOST:10001); "
                             "none: a local Ray")
    parser.add_argument("--plugin", nargs="+", action="extend", default=None, metavar="MODULE",
                        help="modules to import that register more planners (found from the current directory too)")
    parser.add_argument("--baseline", default=None, metavar="NAME[:ARG]",
                        help="one of the --planner names: add each other planner's paired difference to it "
                             "(same episodes): mean and 95 %% t-interval, median, wins/losses, signed-rank p")
    parser.add_argument("--worst", type=int, default=4, help="episodes in the gallery of the worst (0: none)")
    parser.add_argument("--list", action="store_true", help="list the registered planners and exit")
    parser.add_argument("--fresh", action="store_true",
                        help=f"start over: drop the finished episodes of {ROWS_FILE} in --out instead of resuming")
    return parser


def _bench(args) -> None:
    from deburr_env.benchmark.registry import PLANNERS
    from deburr_env.exceptions import ConfigError

    plugins = tuple(args.plugin or ())
    if plugins and os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())  # plugin modules next to where the command runs
    for module in plugins:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise ConfigError(f"plugin {module!r} does not import: {exc}") from None
    if args.list:
        for name, entry in sorted(PLANNERS.items()):
            print(f"{name:22s} {entry.description}")
        return
    if args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    if args.worst < 0:
        raise ConfigError(f"--worst must be >= 0, got {args.worst}")
    from deburr_env.benchmark.suites import suite
    from deburr_env.cli import check_out_dir

    args.suite = args.suite_given or "smoke"
    if args.seeds is not None:
        args.suite = args.seeds
        suite(args.seeds)  # START:STOP checked here, with the fix in its message
    elif args.cell is not None and args.suite_given is None:
        from deburr_env.sim.cells import cell_suite_name

        args.suite = cell_suite_name(args.cell, "test")
    else:
        suite(args.suite)  # a suite's name, or a cell's soles; the message lists them
    planners = list(dict.fromkeys(args.planner or ["pipeline"]))
    if args.baseline is not None and args.baseline not in planners:
        raise ConfigError(f"--baseline {args.baseline!r} is not one of the --planner names {planners}")
    check_out_dir("--out", args.out)  # before the first episode, not after the last
    if args.env_version >= 1 and args.look == "plain":
        raise ConfigError(f"--env-version {args.env_version} is SoleDeburr-v{args.env_version}, whose look is the "
                          "workshop one: drop --look plain")
    args.look = args.look or ("workshop" if args.env_version >= 1 else "plain")
    rows = run_benchmark(planners, args.suite, args.workers, plugins, rows_path=args.out / ROWS_FILE,
                         uncertainty=args.uncertainty, reclamp=not args.single_pass, look=args.look,
                         backend=args.backend, address=args.address, fresh=args.fresh, version=args.env_version,
                         cell=args.cell)
    summary = summarise(rows)
    paired = paired_differences(rows, args.baseline) if args.baseline is not None else {}
    results = {"suite": args.suite, "cell": args.cell, "uncertainty": args.uncertainty,
               "reclamp": not args.single_pass,
               "look": args.look, "env_version": args.env_version, "rows": rows, "summary": summary,
               "paired": paired, **provenance_fields(args.command_line)}
    _write_atomic(args.out / "results.json", json.dumps(results, indent=1))
    board = results_markdown(results)
    _write_atomic(args.out / "results.md", board)
    _figures([r for r in rows if not str(r["failure"]).startswith("error")], args.out, args.worst, plugins)
    print(board)
    errors = [r for r in rows if str(r["failure"]).startswith("error")]
    if errors:
        for r in errors[:10]:
            print(f"{r['planner']} seed {r['seed']}: {r['failure']}", file=sys.stderr)
        sys.exit(f"deburr-bench: {len(errors)} episode(s) raised (rows kept with their error; rerun with the same "
                 f"--out to run only those again)")


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader never sees half a file."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> None:
    from deburr_env.cli import run

    parser = build_parser()
    parser.set_defaults(command_line=command_line("deburr-bench", argv))  # results.json names it
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
