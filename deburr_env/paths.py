"""Where SoleDeburr's files live (one place, so moving a folder is one edit).

The assets (MJCF, meshes, trained weights with their manifests) and the shipped agents are found
from the package itself, never from the working directory:

* installed from a wheel or with ``pip install .``, they sit inside the package,
  at ``deburr_env/assets`` (the repository's top-level ``assets/`` mapped there
  by ``pyproject.toml``);
* in a checkout or an editable install, they are the repository's ``assets/``
  beside the package.

The same holds for ``agents/`` (``deburr_env/agents`` once installed).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["A0509_XML", "AGENTS_DIR", "ASSETS_DIR", "BLADE_XML", "D435I_XML", "HAND_TOOL_XML", "PACKAGE_DIR",
           "WEIGHTS_DIR"]

PACKAGE_DIR = Path(__file__).resolve().parent


def _assets_dir() -> Path:
    for candidate in (PACKAGE_DIR / "assets", PACKAGE_DIR.parent / "assets"):
        if (candidate / "doosan_a0509" / "a0509.xml").is_file():
            return candidate
    # Raised at import: nothing in the package works without its assets.
    from deburr_env.exceptions import DeburrError

    raise DeburrError(f"SoleDeburr's assets are missing: neither {PACKAGE_DIR / 'assets'} nor "
                      f"{PACKAGE_DIR.parent / 'assets'} holds doosan_a0509/a0509.xml; reinstall the package "
                      "(pip install sole-deburr, or pip install . from a checkout)")


ASSETS_DIR = _assets_dir()
A0509_XML = ASSETS_DIR / "doosan_a0509" / "a0509.xml"
BLADE_XML = ASSETS_DIR / "deburr_blade" / "blade.xml"
#: The manual tool and the expert's hand of the demonstrations.
HAND_TOOL_XML = ASSETS_DIR / "deburr_blade" / "hand_tool.xml"
D435I_XML = ASSETS_DIR / "realsense_d435i" / "d435i.xml"
#: The shipped trained weights and their manifests.
WEIGHTS_DIR = ASSETS_DIR / "weights"


def _agents_dir() -> Path:
    for candidate in (PACKAGE_DIR / "agents", PACKAGE_DIR.parent / "agents"):
        if (candidate / "hyperparams").is_dir():
            return candidate
    return PACKAGE_DIR.parent / "agents"  # none shipped: names resolve nowhere, paths still work


#: The shipped residual agents (one folder each) and their hyperparameter files (``hyperparams/``):
#: the repository's top-level ``agents/``, mapped into the package as ``deburr_env/agents``.
AGENTS_DIR = _agents_dir()
