"""The package installs like one: the wheel holds every module, asset and weight file, and an installed
copy runs outside the checkout without reading anything from the working directory."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _tracked(prefix: str) -> list[str]:
    out = subprocess.run(["git", "ls-files", prefix], cwd=REPO, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    return [f for f in out.stdout.splitlines() if (REPO / f).is_file()]


def test_pyproject_lists_every_package():
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {str(p.parent.relative_to(REPO)).replace(os.sep, ".") for p in (REPO / "deburr_env").rglob("__init__.py")}
    assert listed == found | {"deburr_env.assets", "deburr_env.agents"}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out),
                    str(REPO)], check=True, capture_output=True, text=True)
    (whl,) = out.glob("sole_deburr-*.whl")
    return whl


def test_the_wheel_holds_every_module_asset_and_weight_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = [f for f in _tracked("deburr_env") if f.endswith(".py") or f.endswith("py.typed")]
    assets = _tracked("assets") + _tracked("agents")
    assert any(a.endswith(".safetensors") for a in assets) and any(a.endswith(".xml") for a in assets)
    missing = [f for f in modules if f not in names]
    missing += [a for a in assets if "deburr_env/" + a not in names]
    assert not missing, f"not in the wheel: {missing}"
    assert not [n for n in names if n.startswith("assets/") or "__pycache__" in n]


def test_an_installed_copy_runs_outside_the_checkout_and_ignores_the_working_directory(wheel, tmp_path):
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, text=True)
    work = tmp_path / "work"
    work.mkdir()
    # Weights in the working directory must not replace the shipped ones.
    (work / "segmenter.safetensors").write_bytes(b"not weights")
    (work / "segmenter.json").write_text('{"sha256": "0"}')
    script = (
        "import deburr_env, gymnasium as gym, numpy as np\n"
        "from deburr_env.paths import ASSETS_DIR\n"
        f"assert deburr_env.__file__.startswith({str(site)!r}), deburr_env.__file__\n"
        f"assert str(ASSETS_DIR).startswith({str(site)!r}), ASSETS_DIR\n"
        "env = gym.make('SoleDeburr-v0', perception='pipeline')\n"
        "obs, info = env.reset(seed=0)\n"
        "for _ in range(20):\n"
        "    obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))\n"
        "assert info['failure'] == '' and env.unwrapped.perception.poa > 0.98\n"
        "print('ok', info['path_steps'] if 'path_steps' in info else '')\n"
    )
    env = dict(os.environ, PYTHONPATH=str(site))
    out = subprocess.run([sys.executable, "-c", script], cwd=work, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.startswith("ok")
