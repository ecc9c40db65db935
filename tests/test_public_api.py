"""Every public name imports; importing the package sets MUJOCO_GL before mujoco."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys

import pytest

PACKAGES = ["deburr_env", "deburr_env.geometry", "deburr_env.sim", "deburr_env.perception", "deburr_env.planning",
            "deburr_env.residual", "deburr_env.control", "deburr_env.envs", "deburr_env.benchmark", "deburr_env.lfd"]


@pytest.mark.parametrize("name", PACKAGES)
def test_every_all_name_resolves(name):
    mod = importlib.import_module(name)
    for attr in mod.__all__:
        assert hasattr(mod, attr), f"{name}.__all__ lists missing {attr}"


def test_import_sets_mujoco_gl_to_egl_when_unset():
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run([sys.executable, "-c", "import os, deburr_env, mujoco; print(os.environ['MUJOCO_GL'])"],
                         env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "egl"


def test_import_keeps_an_explicit_mujoco_gl():
    env = dict(os.environ, MUJOCO_GL="osmesa")
    out = subprocess.run([sys.executable, "-c", "import os, deburr_env; print(os.environ['MUJOCO_GL'])"],
                         env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "osmesa"


def test_import_registers_the_env():
    import deburr_env  # noqa: F401

    import gymnasium as gym

    assert "SoleDeburr-v0" in gym.registry


def test_subpackages_load_on_first_use_and_help_works_right_after_import():
    code = ("import sys, pydoc, deburr_env\n"
            "assert 'deburr_env.envs' not in sys.modules and 'torch' not in sys.modules\n"
            "text = pydoc.render_doc(deburr_env.envs.SoleDeburrEnv)\n"
            "assert 'Action Space' in text and 'Observation Space' in text\n"
            "from deburr_env.sim import *  # noqa: F403\n"
            "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]
