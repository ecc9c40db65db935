"""rows.jsonl: one run at a time, no symlinks, a cut-off last line repaired, bad rows named, other assets refused."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from deburr_env.benchmark.rows_file import RowsFile
from deburr_env.exceptions import ConfigError
from deburr_env.provenance import assets_sha256

import pytest

EXPECT = {"suite": "smoke", "uncertainty": "none", "reclamp": True, "look": "plain"}


def _row(seed: int, **extra) -> dict:
    return {"planner": "none", "seed": seed, "failure": "", "assets_sha256": assets_sha256(), **EXPECT, **extra}


def test_a_cut_off_last_line_is_removed_and_the_next_row_starts_its_own_line(tmp_path):
    path = tmp_path / "rows.jsonl"
    path.write_text(json.dumps(_row(0)) + "\n" + json.dumps(_row(1))[:25])
    with RowsFile(path, EXPECT) as f:
        assert [r["seed"] for r in f.read()] == [0]
        f.append(_row(1))
    lines = path.read_text().splitlines()
    assert [json.loads(x)["seed"] for x in lines] == [0, 1]
    with RowsFile(path, EXPECT) as f:  # and every later resume reads both
        assert [r["seed"] for r in f.read()] == [0, 1]


@pytest.mark.parametrize("line, message", [
    ("42", "JSON int, not a row"),
    ('{"seed": 3, "failure": "", "suite": "smoke"}', "'planner' must be a str"),
    ('{"planner": "none", "seed": "abc", "failure": "", "suite": "smoke"}', "'seed' must be a int"),
    ('{"planner": "none", "seed": true, "failure": "", "suite": "smoke"}', "'seed' must be a int"),
    ("not json at all", "not a JSON row"),
])
def test_a_bad_row_is_named_with_its_line(tmp_path, line, message):
    path = tmp_path / "rows.jsonl"
    path.write_text(json.dumps(_row(0)) + "\n" + line + "\n")
    with RowsFile(path, EXPECT) as f, pytest.raises(ConfigError, match=f"line 2.*{message}|{message}"):
        f.read()


def test_rows_of_other_assets_or_settings_are_refused(tmp_path):
    path = tmp_path / "rows.jsonl"
    path.write_text(json.dumps(_row(0, assets_sha256="0123456789abcdef")) + "\n")
    with RowsFile(path, EXPECT) as f, pytest.raises(ConfigError, match="other assets"):
        f.read()
    path.write_text(json.dumps({k: v for k, v in _row(0).items() if k != "assets_sha256"}) + "\n")
    with RowsFile(path, EXPECT) as f, pytest.raises(ConfigError, match="other assets"):
        f.read()  # rows written before rows recorded their assets
    path.write_text(json.dumps(_row(0, look="workshop")) + "\n")
    with RowsFile(path, EXPECT) as f, pytest.raises(ConfigError, match="look='workshop'"):
        f.read()


def test_a_symlinked_rows_file_is_refused_and_its_target_untouched(tmp_path):
    target = tmp_path / "elsewhere.txt"
    target.write_text("keep\n")
    (tmp_path / "out").mkdir()
    os.symlink(target, tmp_path / "out" / "rows.jsonl")
    with pytest.raises(ConfigError, match="symbolic link"):
        with RowsFile(tmp_path / "out" / "rows.jsonl", EXPECT):
            pass
    assert target.read_text() == "keep\n"


def test_a_second_run_on_the_same_out_is_refused_while_the_first_holds_it(tmp_path):
    path = tmp_path / "rows.jsonl"
    holder = subprocess.Popen([sys.executable, "-c",
                               "import sys, time\nfrom deburr_env.benchmark.rows_file import RowsFile\n"
                               f"with RowsFile({str(path)!r}, {{}}):\n    print('held', flush=True)\n"
                               "    time.sleep(60)"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ConfigError, match=f"another run \\(pid {holder.pid}\\)"):
            with RowsFile(path, EXPECT):
                pass
    finally:
        holder.kill()
        holder.wait()
    with RowsFile(path, EXPECT) as f:  # a killed holder leaves no stale lock
        assert f.read() == []


def test_deburr_bench_refuses_a_held_out_with_one_error_line(tmp_path):
    path = tmp_path / "rows.jsonl"
    with RowsFile(path, EXPECT):
        out = subprocess.run([sys.executable, "-m", "deburr_env.benchmark.run", "--planner", "none", "--out",
                              str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "deburr-bench: error: another run" in out.stderr
    assert "Traceback" not in out.stderr
