"""deburr-plan: the saved example plans the env's path; photos with no sole of the outline in view are refused."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from deburr_env.exceptions import ConfigError, InputError, ViewError
from deburr_env.export.drl_check import read_drl
from deburr_env.geometry.polygon import load_outline
from deburr_env.photo.calibration import load_calibration
from deburr_env.photo.plan import SoleCad, plan_from_photo

import cv2
import gymnasium as gym
import numpy as np
import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "example_photo"


@pytest.fixture(scope="module")
def example():
    sole = json.loads((EXAMPLE / "sole.json").read_text())
    photo = cv2.cvtColor(cv2.imread(str(EXAMPLE / "home.png")), cv2.COLOR_BGR2RGB)
    cad = SoleCad(load_outline(EXAMPLE / "outline.csv"), sole["thickness_mm"], sole["parting_z_mm"])
    return photo, cad, load_calibration(EXAMPLE / "cell.yaml"), sole


def test_the_example_plans_the_path_the_env_planned(example):
    photo, cad, calibration, sole = example
    env = gym.make("SoleDeburr-v0", perception="pipeline")
    env.reset(seed=sole["seed"])
    u = env.unwrapped
    assert np.array_equal(photo, u.home_image)  # the example is this seed's home image, saved losslessly
    plan = plan_from_photo(photo, cad, calibration, pipeline=u.planner.pipeline)
    assert len(plan.path) == len(u.path)
    assert np.abs(plan.path.T_base_tcp - u.path.T_base_tcp).max() < 1e-8  # [m]: the calibration file's rounding
    assert plan.check["retimes"] == sole["path_retimes"]
    # Burr regions in the fixture frame: their total area near the true burrs' visible area.
    true_mm2 = u.cutting.scores().scored_burr_mm2
    found = sum(b.area_mm2 for b in plan.burrs)
    assert 0.6 * true_mm2 < found < 1.3 * true_mm2
    env.close()


def test_deburr_plan_writes_every_output(example, tmp_path):
    _, _, _, sole = example
    cmd = [sys.executable, "-m", "deburr_env.tools.plan", str(EXAMPLE / "home.png"), "--outline",
           str(EXAMPLE / "outline.csv"), "--calibration", str(EXAMPLE / "cell.yaml"), "--thickness-mm",
           f"{sole['thickness_mm']:.3f}", "--parting-mm", f"{sole['parting_z_mm']:.3f}", "--out", str(tmp_path)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    names = {p.name for p in tmp_path.iterdir()}
    assert names == {"stages.png", "burr_mask.png", "burrs.json", "report.json", "report.md", "path.csv", "path.json",
                     "path.drl", "path_ros.json", "path_ros.csv", "path_joints.csv", "path_joints.json"}
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["poa"] > 0.99 and report["strokes"] >= 1 and report["burrs"] >= 1
    burrs = json.loads((tmp_path / "burrs.json").read_text())
    assert burrs["frame"] == "fixture" and all(len(r["polygon_mm"]) >= 3 for r in burrs["regions"])
    mask = cv2.imread(str(tmp_path / "burr_mask.png"), cv2.IMREAD_GRAYSCALE)
    assert mask.shape == (480, 640) and set(np.unique(mask)) <= {0, 255}
    reading = read_drl(tmp_path / "path.drl")
    assert reading.splines() and reading.angle_jumps() == 0


@pytest.mark.parametrize("variant, message", [
    ("noise", "no sole of this outline in view"),
    ("grey", "no sole of this outline in view"),
    ("out_of_view", "touches the image border"),
    ("other_outline", "does not fit"),
])
def test_photos_without_this_sole_in_view_are_refused(example, variant, message):
    photo, cad, calibration, _ = example
    if variant == "noise":
        photo = np.random.default_rng(0).integers(0, 256, photo.shape, dtype=np.uint8)
    elif variant == "grey":
        photo = np.full_like(photo, 128)
    elif variant == "out_of_view":
        photo = np.roll(photo, -photo.shape[1] // 2, axis=1)  # the sole's middle on the left border
    else:  # the outline of a sole one size smaller
        cad = SoleCad(cad.outline_mm * 0.85, cad.thickness_mm, cad.parting_z_mm)
    with pytest.raises(ViewError, match=message):
        plan_from_photo(photo, cad, calibration)


def test_bad_inputs_name_the_problem(example, tmp_path):
    photo, cad, calibration, _ = example
    with pytest.raises(ConfigError, match="640x480"):
        plan_from_photo(cv2.resize(photo, (320, 240)), cad, calibration)
    with pytest.raises(InputError, match="uint8"):
        plan_from_photo(photo.astype(np.float32), cad, calibration)
    with pytest.raises(ConfigError, match="parting_z_mm"):
        SoleCad(cad.outline_mm, 10.0, 12.0)
    (tmp_path / "text.png").write_text("not an image")
    out = subprocess.run([sys.executable, "-m", "deburr_env.tools.plan", str(tmp_path / "text.png"), "--outline",
                          str(EXAMPLE / "outline.csv"), "--calibration", str(EXAMPLE / "cell.yaml"), "--out",
                          str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "not an image" in out.stderr and "Traceback" not in out.stderr


def test_a_hostile_photo_name_stays_a_comment_and_a_cell(example, tmp_path):
    import shutil

    _, _, _, sole = example
    name = 'x\nimport os; os.system("id") #|<b>.png'
    shutil.copy(EXAMPLE / "home.png", tmp_path / name)
    cmd = [sys.executable, "-m", "deburr_env.tools.plan", str(tmp_path / name), "--outline",
           str(EXAMPLE / "outline.csv"), "--calibration", str(EXAMPLE / "cell.yaml"), "--thickness-mm",
           f"{sole['thickness_mm']:.3f}", "--parting-mm", f"{sole['parting_z_mm']:.3f}", "--out", str(tmp_path / "o")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    drl = (tmp_path / "o" / "path.drl").read_text()
    assert not any(line.lstrip().startswith("import") for line in drl.splitlines())
    read_drl(tmp_path / "o" / "path.drl")
    report = (tmp_path / "o" / "report.md").read_text().splitlines()
    assert report[0].startswith("# Deburring plan for ") and "\\nimport os" in report[0]
    assert "<b>" not in report[0] and "\\|" in report[0]
    assert json.loads((tmp_path / "o" / "report.json").read_text())["photo"].endswith(name)


def test_an_image_too_large_is_refused_from_its_header_before_decoding(tmp_path):
    import struct
    import time
    import zlib

    from deburr_env.photo.photo_file import read_photo

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    # A 30000 x 30000 PNG header over a few compressed rows: decoding it all would take gigabytes.
    ihdr = struct.pack(">IIBBBBB", 30000, 30000, 8, 2, 0, 0, 0)
    body = zlib.compress(b"\0" * (3 * 30000 + 1) * 16, 9)
    (tmp_path / "bomb.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", body)
                                        + chunk(b"IEND", b""))
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="by its header"):
        read_photo(tmp_path / "bomb.png")
    assert time.perf_counter() - t0 < 1.0
    (tmp_path / "a.gif").write_bytes(b"GIF89a" + b"\0" * 64)
    with pytest.raises(InputError):
        read_photo(tmp_path / "a.gif")
    with pytest.raises(FileNotFoundError, match="folder"):
        read_photo(tmp_path)


def test_the_example_is_written_on_demand_from_any_directory(tmp_path, monkeypatch, capsys):
    """``deburr-plan --example DIR`` writes the docs' example (an installed wheel has no docs/) and its command."""
    from deburr_env.tools.plan import main

    monkeypatch.chdir(tmp_path)
    main(["--example", "example"])
    command = capsys.readouterr().out.strip()
    assert command.startswith("deburr-plan example/home.png --outline example/outline.csv")
    for name in ("outline.csv", "cell.yaml", "sole.json"):
        assert (tmp_path / "example" / name).read_text() == (EXAMPLE / name).read_text()
    assert np.array_equal(cv2.imread(str(tmp_path / "example" / "home.png")), cv2.imread(str(EXAMPLE / "home.png")))
    with pytest.raises(SystemExit) as stop:
        main(["--outline", "example/outline.csv"])
    assert stop.value.code == 2 and "calibration" in capsys.readouterr().err
