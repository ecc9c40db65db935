"""Where SoleDeburr's files live (one place, so moving a folder is one edit).

The assets (MJCF, meshes, trained weights with their manifests) are found
from the package itself, never from the working directory:

* installed from a wheel or with ``pip install .``, they sit inside the package,
  at ``deburr_env/assets`` (the repository's top-level ``assets/`` mapped there
  by ``pyproject.toml``);
* in a checkout or an editable install, they are the repository's ``assets/``
  beside the package.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["A0509_XML", "ASSETS_DIR", "BLADE_XML", "D435I_XML", "PACKAGE_DIR", "WEIGHTS_DIR"]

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
D435I_XML = ASSETS_DIR / "realsense_d435i" / "d435i.xml"
#: The shipped trained weights and their manifests.
WEIGHTS_DIR = ASSETS_DIR / "weights"
