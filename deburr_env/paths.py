"""Where SoleDeburr's files live (one place, so moving a folder is one edit)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["A0509_XML", "ASSETS_DIR", "BLADE_XML", "D435I_XML", "PACKAGE_DIR", "REPO_DIR", "WEIGHTS_DIR"]

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_DIR = PACKAGE_DIR.parent
ASSETS_DIR = REPO_DIR / "assets"
A0509_XML = ASSETS_DIR / "doosan_a0509" / "a0509.xml"
BLADE_XML = ASSETS_DIR / "deburr_blade" / "blade.xml"
D435I_XML = ASSETS_DIR / "realsense_d435i" / "d435i.xml"
WEIGHTS_DIR = ASSETS_DIR / "weights"
