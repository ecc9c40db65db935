"""The planner benchmark on the smoke suite: planners, determinism, the zero planner, outputs."""

from __future__ import annotations

import json

from deburr_env.benchmark import PLANNERS, BenchPlanner, make_planner, register_planner, suite
from deburr_env.benchmark.run import SCORE_KEYS, leaderboard, main, run_benchmark, run_episode, summarise
from deburr_env.exceptions import ConfigError, WeightsError
from deburr_env.planning import OraclePlanner

import pytest


@pytest.fixture(scope="module")
def smoke_rows():
    return run_benchmark(["oracle", "pipeline", "none"], "smoke", progress=False)


def test_suites_cover_families_sides_and_lighting():
    eps = suite("dev")
    assert len(eps) == 50 and len({e.seed for e in eps}) == 50
    assert {e.family for e in eps} == {"sneaker", "dress", "boot", "sandal"}
    assert {e.side for e in eps} == {"left", "right"} and {e.lighting for e in eps} == {"standard", "brighter",
                                                                                         "darker"}
    smoke = suite("smoke")
    assert len(smoke) == 5 and len({e.lighting for e in smoke}) == 3 and len({e.side for e in smoke}) == 2
    assert not {e.seed for e in smoke} & {e.seed for e in eps} & {e.seed for e in suite("test")}
    with pytest.raises(ConfigError):
        suite("huge")


def test_oracle_beats_pipeline_and_the_zero_planner_scores_nothing(smoke_rows):
    s = summarise(smoke_rows)
    assert s["oracle"]["removed_burr_fraction"]["mean"] >= 0.95
    # Away from the clamps the truth cuts at least as well as perception; next to them the oracle's paths
    # are re-planned with wider keep-out zones when they would touch a clamp, so there it may cut less.
    assert (s["oracle"]["removed_clamp_free_fraction"]["mean"]
            >= s["pipeline"]["removed_clamp_free_fraction"]["mean"])
    for r in smoke_rows:
        if r["planner"] == "none":
            assert r["removed_burr_mm2"] == 0.0 and r["gouge_mm2"] == 0.0
        assert r["failure"] == ""
    board = leaderboard(s, "smoke")
    assert board.index("`oracle`") < board.index("`none`")


def test_deterministic(smoke_rows):
    again = run_episode("oracle", suite("smoke")[2])
    first = next(r for r in smoke_rows if r["planner"] == "oracle" and r["seed"] == suite("smoke")[2].seed)
    for k in SCORE_KEYS:
        assert again[k] == first[k]


def test_a_planner_plugs_in_without_editing_the_benchmark():
    name = "test-oracle-vertical"
    if name not in PLANNERS:
        @register_planner(name, "oracle with a vertical tool")
        def _factory(arg=None):
            from deburr_env.benchmark.registry import R_VERTICAL
            from deburr_env.planning import pose_from_rotation

            return BenchPlanner(OraclePlanner(T_burr_tcp=pose_from_rotation(R_VERTICAL)))

    row = run_episode(name, suite("smoke")[0])
    assert 0.0 <= row["removed_burr_fraction"] <= 1.0
    with pytest.raises(ConfigError, match="registered"):
        make_planner("no-such-planner")
    with pytest.raises(ConfigError, match="already"):
        register_planner("oracle")(lambda arg=None: None)
    with pytest.raises(ConfigError, match="unpickles"):
        make_planner("residual:/no/such/model.zip")
    with pytest.raises(WeightsError, match="does not exist"):
        make_planner("residual:/no/such/agent")


def test_cli_writes_every_output_with_two_workers(tmp_path):
    main(["--planner", "none", "--suite", "smoke", "--out", str(tmp_path), "--workers", "2", "--worst", "1"])
    data = json.loads((tmp_path / "results.json").read_text())
    assert len(data["rows"]) == 5 and data["summary"]["none"]["episodes"] == 5
    assert [r["seed"] for r in data["rows"]] == [e.seed for e in suite("smoke")]
    assert "| rank | planner |" in (tmp_path / "results.md").read_text()
    assert (tmp_path / "scores.png").stat().st_size > 1000 and (tmp_path / "worst.png").stat().st_size > 1000


class _FlakyPlanner:
    """Raises on odd seeds."""

    def plan(self, context):
        if context.rng is not None and self.calls % 2:
            self.calls += 1
            raise RuntimeError("flaky planner")
        self.calls += 1
        return OraclePlanner().plan(context)

    calls = 0


def test_a_raising_episode_is_a_row_and_the_run_resumes(tmp_path):
    import json

    from deburr_env.benchmark.run import ROWS_FILE, run_benchmark, summarise

    name = "test-flaky"
    if name not in PLANNERS:
        register_planner(name, "raises on every other episode")(lambda arg=None: BenchPlanner(_FlakyPlanner()))
    rows_path = tmp_path / ROWS_FILE
    rows = run_benchmark([name, "none"], "smoke", progress=False, rows_path=rows_path)
    errors = [r for r in rows if r["failure"].startswith("error")]
    assert len(rows) == 10 and 1 <= len(errors) <= 3 and "flaky planner" in errors[0]["failure"]
    assert len(rows_path.read_text().splitlines()) == 10
    s = summarise(rows)
    assert s[name]["errors"] == len(errors) and s["none"]["errors"] == 0
    # A stop mid-run: keep 6 rows (one cut in half); the rerun runs the rest and the errors again.
    lines = [json.loads(x) for x in rows_path.read_text().splitlines()]
    kept = [x for x in lines if not x["failure"].startswith("error")][:6]
    rows_path.write_text("".join(json.dumps(x) + "\n" for x in kept) + '{"planner": "no')
    again = run_benchmark([name, "none"], "smoke", progress=False, rows_path=rows_path)
    assert len(again) == 10
    kept_keys = {(x["planner"], x["seed"]) for x in kept}
    for r in again:
        if (r["planner"], r["seed"]) in kept_keys:
            assert r in kept


def test_an_unwritable_out_is_refused_before_any_episode(tmp_path):
    import subprocess
    import sys

    blocker = tmp_path / "file"
    blocker.write_text("")
    out = subprocess.run([sys.executable, "-c", "from deburr_env.benchmark.run import main;"
                          f"main(['--planner', 'none', '--out', {str(blocker / 'out')!r}])"],
                         capture_output=True, text=True)
    assert out.returncode == 2 and "cannot write" in out.stderr and "smoke" not in out.stderr


def test_an_uncertainty_level_is_kept_in_the_rows_and_a_resume_at_another_is_refused(tmp_path):
    from deburr_env.benchmark.run import ROWS_FILE

    rows_path = tmp_path / ROWS_FILE
    rows = run_benchmark(["none"], "smoke", progress=False, rows_path=rows_path, uncertainty="typical")
    assert rows and all(r["uncertainty"] == "typical" for r in rows)
    with pytest.raises(ConfigError, match="uncertainty"):
        run_benchmark(["none"], "smoke", progress=False, rows_path=rows_path)  # "none" into typical's rows
    with pytest.raises(ConfigError, match="uncertainty"):
        run_benchmark(["none"], "smoke", progress=False, uncertainty="huge")


def test_the_workshop_look_is_kept_in_the_rows_and_a_resume_in_the_plain_look_is_refused(tmp_path):
    from deburr_env.benchmark.run import ROWS_FILE

    rows_path = tmp_path / ROWS_FILE
    rows = run_benchmark(["none"], "smoke", progress=False, rows_path=rows_path, look="workshop")
    assert rows and all(r["look"] == "workshop" and not r["failure"] for r in rows)
    with pytest.raises(ConfigError, match="look"):
        run_benchmark(["none"], "smoke", progress=False, rows_path=rows_path)
    with pytest.raises(ConfigError, match="look"):
        run_benchmark(["none"], "smoke", progress=False, look="studio")


def test_version_1_runs_v1s_arguments_and_a_resume_at_version_0_is_refused(tmp_path):
    from deburr_env import NEXT_VERSION_KWARGS
    from deburr_env.benchmark.run import ROWS_FILE, _env_for

    rows_path = tmp_path / ROWS_FILE
    rows = run_benchmark(["none"], "smoke", progress=False, rows_path=rows_path, version=1)
    assert rows and all(r["env_version"] == 1 and r["look"] == "workshop" and not r["failure"] for r in rows)
    env, _ = _env_for("none", "none", True, "workshop", 1)
    assert env.unwrapped.replan_looks_again is NEXT_VERSION_KWARGS["replan_looks_again"] is False
    with pytest.raises(ConfigError, match="env_version"):
        run_benchmark(["none"], "smoke", progress=False, rows_path=rows_path, look="workshop")
    with pytest.raises(ConfigError, match="version"):
        run_benchmark(["none"], "smoke", progress=False, version=3)
    v2, _ = _env_for("pipeline", "none", True, "workshop", 2)
    assert v2.unwrapped.fit_rings is True and v2.unwrapped.refiner_box == "fixed"
    with pytest.raises(SystemExit):  # the CLI says why (drop --look plain) and exits 2
        main(["--planner", "none", "--env-version", "1", "--look", "plain", "--out", str(tmp_path / "b")])


def test_paired_differences_pair_seeds_and_leave_errors_out():
    from deburr_env.benchmark.compare import paired_differences, paired_table

    def row(planner, seed, removed, failure=""):
        return {"planner": planner, "seed": seed, "failure": failure, "removed_burr_fraction": removed,
                "removed_clamp_free_fraction": removed, "gouge_mm2": 1.0, "net_removed_mm2": 100 * removed}

    rows = [row("a", s, 0.5 + 0.01 * s) for s in range(4)] + [row("b", s, 0.6 + 0.01 * s) for s in range(4)]
    rows.append(row("b", 9, 1.0))  # no partner: left out
    rows[1]["failure"] = "error: boom"  # a's seed 1 raised: its pair is left out
    paired = paired_differences(rows, "a")
    assert paired["b"]["episodes"] == 3
    assert paired["b"]["removed_burr_fraction"]["mean"] == pytest.approx(0.1)
    assert paired["b"]["removed_burr_fraction"]["ci95"] == pytest.approx(0.0, abs=1e-12)
    assert "`b` | 3 | +10.0" in paired_table(paired)


def test_the_cli_baseline_must_be_one_of_the_planners(tmp_path):
    with pytest.raises(SystemExit):
        main(["--planner", "none", "--baseline", "oracle", "--out", str(tmp_path)])
    main(["--planner", "none", "oracle", "--baseline", "none", "--suite", "smoke", "--out", str(tmp_path),
          "--worst", "0"])
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["paired"]["oracle"]["episodes"] == 5 and data["paired"]["oracle"]["net_removed_mm2"]["mean"] > 0
    assert "Paired differences to `none`" in (tmp_path / "results.md").read_text()


def test_a_residual_agent_is_found_by_name_or_path_and_a_wrong_name_lists_the_shipped_ones(tmp_path):
    from deburr_env.benchmark.registry import agent_folder

    assert agent_folder(str(tmp_path)) == tmp_path
    with pytest.raises(ConfigError, match="shipped agents"):
        make_planner("residual:no-such-agent")
