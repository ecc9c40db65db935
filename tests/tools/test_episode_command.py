"""deburr-episode: scores, the stages, every path export and the joints the arm followed."""

from __future__ import annotations

import json

from deburr_env.export.drl_check import read_drl
from deburr_env.export.joints import read_points
from deburr_env.export.limits import DRCF
from deburr_env.tools import episode

import numpy as np


def test_episode_writes_scores_exports_and_the_followed_joints(tmp_path, capsys):
    episode.main(["--seed", "0", "--perception", "oracle", "--gif-every", "0", "--out", str(tmp_path)])
    printed = json.loads(capsys.readouterr().out)
    assert printed["removed_burr_fraction"] > 0.9
    for stem in ("path", "path_pass2")[:1 + (printed["passes"] > 1)]:
        for suffix in (".csv", ".json", ".drl", "_ros.json", "_ros.csv", "_joints.csv", "_joints.json"):
            assert (tmp_path / f"{stem}{suffix}").is_file()
        assert read_drl(tmp_path / f"{stem}.drl").angle_jumps() == 0
        planned = json.loads((tmp_path / f"{stem}_joints.json").read_text())
        read = read_points(planned["points"], planned["dt_s"], DRCF.speed_rad_s, DRCF.accel_rad_s2)
        assert read["rest"] == 0.0 and read["speed"] <= 1 + 1e-6 and read["acceleration"] <= 1 + 1e-6
        assert max(read["velocity_vs_positions"], read["acceleration_vs_positions"]) < 0.02
    followed = json.loads((tmp_path / "joints.json").read_text())
    read = read_points(followed["points"], followed["dt_s"], DRCF.speed_rad_s, DRCF.accel_rad_s2)
    assert read["rest"] == 0.0 and max(read["velocity_vs_positions"], read["acceleration_vs_positions"]) < 0.02
    rows = np.loadtxt(tmp_path / "joints.csv", delimiter=",", skiprows=1)
    assert (rows[:, 1] >= 0).sum() == printed["steps"]  # one row per control step, and the rest points
    assert np.allclose(np.diff(rows[:, 0]), 0.02) and rows[0, 0] == 0.0
    assert set(np.unique(rows[:, 2])) <= {0.0, 1.0} and rows[-1, 2] == printed["passes"] - 1
    for p in np.unique(rows[:, 2]):  # joint angles [rad], continuous within a pass (the arm is put home between)
        assert np.abs(np.diff(rows[rows[:, 2] == p, 3:], axis=0)).max() < 0.1
