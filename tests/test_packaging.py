"""The package installs like one: the wheel holds every module, asset and weight file, and an installed
copy runs outside the checkout without reading anything from the working directory."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

from deburr_env.tools.figures import FIGURE_COMMANDS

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


# Values of these options are what a command writes, not what it reads: a checkout path there is fine.
_OUTPUT_OPTIONS = {"--out", "--json", "--figure", "--ship"}


def readme_commands() -> list[list[str]]:
    """Every ``deburr-*`` command the READMEs and the usage guide show (code blocks and inline code), as argument
    lists.

    ``[...]`` marks an optional part (kept, without the brackets), ``A|B`` alternatives (the first is kept),
    ``...`` an elision (dropped).
    """
    import re
    import shlex

    text = "\n".join((REPO / f).read_text() for f in ("README.md", "agents/README.md", "docs/using.md"))
    found, blocks, block, fence = [], [], None, None
    for line in text.splitlines():
        if line.startswith("```"):
            if fence is None:
                fence, block = line[3:].strip(), []
            else:
                if fence in ("", "bash", "sh"):
                    blocks.append("\n".join(block))
                fence = None
        elif fence is not None:
            block.append(line)
    for block in blocks:
        for line in re.sub(r"\\\n\s*", " ", block).splitlines():
            for part in re.split(r"\s*(?:&&|;)\s*", line.split(" #")[0].strip()):
                found.append(part.removeprefix(".venv/bin/"))
    found += re.findall(r"`(deburr-[a-z-]+(?: [^`]*)?)`", re.sub(r"```.*?```", "", text, flags=re.S))
    out = []
    for command in found:
        if not re.match(r"deburr-[a-z-]+( |$)", command):  # a command, not a list of names
            continue
        tokens = [t.split("|")[0] for t in shlex.split(command.replace("[", " ").replace("]", " ")) if t != "..."]
        if tokens not in out:
            out.append(tokens)
    return out


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    site = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, text=True)
    return site


def test_every_readme_command_is_installed_takes_its_options_and_reads_no_checkout_file(installed, tmp_path):
    commands = readme_commands()
    assert len(commands) > 40 and any(c[0] == "deburr-plan" for c in commands)
    env = dict(os.environ, PYTHONPATH=str(installed), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    helps: dict[tuple[str, ...], str] = {}
    problems = []
    for tokens in commands:
        script = installed / "bin" / tokens[0]
        if not script.is_file():
            problems.append(f"{tokens[0]}: not installed by the wheel")
            continue
        subcommands = {"deburr-lfd": ("data", "train", "learn", "eval"), "deburr-figures": tuple(FIGURE_COMMANDS)}
        sub = tuple(tokens[:2]) if len(tokens) > 1 and tokens[1] in subcommands.get(tokens[0], ()) else (tokens[0],)
        if sub not in helps:
            run = subprocess.run([sys.executable, str(script), *sub[1:], "--help"], cwd=tmp_path, env=env,
                                 capture_output=True, text=True)
            helps[sub] = run.stdout if run.returncode == 0 else ""
            if run.returncode != 0:
                problems.append(f"{' '.join(sub)} --help: exit {run.returncode}: {run.stderr[-500:]}")
        for i, t in enumerate(tokens[1:], 1):
            if t.startswith("--") and helps[sub] and t.split("=")[0] not in helps[sub]:
                problems.append(f"{' '.join(tokens)}: {t} is not an option of {' '.join(sub)}")
            if (t.startswith(("docs/", "agents/", "assets/")) and tokens[i - 1] not in _OUTPUT_OPTIONS
                    and "*" not in t):
                problems.append(f"{' '.join(tokens)}: reads {t}, which only a checkout has")
    assert not problems, "\n".join(problems)


def test_the_readme_s_photo_commands_and_shipped_names_run_from_an_installed_wheel(installed, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(installed), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    bin_ = installed / "bin"

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, *map(str, args)], cwd=tmp_path, env=env, capture_output=True, text=True)

    made = run(bin_ / "deburr-plan", "--example", "example")
    assert made.returncode == 0, made.stderr[-2000:]
    planned = run(bin_ / "deburr-plan", "example/home.png", "--outline", "example/outline.csv", "--calibration",
                  "example/cell.yaml", "--thickness-mm", "10.811", "--parting-mm", "5.891", "--out", "runs/plan")
    assert planned.returncode == 0, planned.stderr[-2000:]
    assert (tmp_path / "runs/plan/path.drl").is_file() and (tmp_path / "runs/plan/path_joints.json").is_file()
    names = run("-c", "from deburr_env.tools.train import resolve_conf, resolve_sweep\n"
                      "for n in ('sac', 'ppo', 'td3bc'): print(resolve_conf(n, n))\n"
                      "print(resolve_sweep('sac', 'sac'))")
    assert names.returncode == 0, names.stderr[-2000:]
    assert all(line.startswith(str(installed)) for line in names.stdout.split())
