"""Menagerie-style layout: every asset folder has README, LICENSE, CHANGELOG and an XML that compiles."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.paths import ASSETS_DIR

import mujoco
import pytest

FOLDERS = ["doosan_a0509", "deburr_blade", "realsense_d435i"]


@pytest.mark.parametrize("folder", FOLDERS)
def test_asset_folder_has_readme_license_changelog(folder):
    d = ASSETS_DIR / folder
    for name in ("README.md", "LICENSE", "CHANGELOG.md"):
        assert (d / name).is_file(), f"{folder}/{name} missing"


@pytest.mark.parametrize("folder", FOLDERS)
def test_every_asset_xml_compiles(folder):
    for xml in (ASSETS_DIR / folder).glob("*.xml"):
        mujoco.MjModel.from_xml_path(str(xml))


def test_robot_names_follow_the_convention():
    m = mujoco.MjModel.from_xml_path(str(ASSETS_DIR / "doosan_a0509" / "a0509.xml"))
    for i in range(1, 7):
        assert m.body(f"link_{i}").id >= 0
        assert m.joint(f"joint_{i}").id >= 0
        assert m.actuator(f"joint_{i}").trnid[0] == m.joint(f"joint_{i}").id
    assert m.site("attachment_site").id >= 0
    assert m.key("home").id == 0
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.timestep == 0.002
