"""The shipped assets match their manifest; an edited or broken asset is named; rows say which assets ran."""

from __future__ import annotations

import shutil

from deburr_env.paths import ASSETS_DIR
from deburr_env.provenance import AssetError, asset_files, assets_sha256, changed_assets, load_mjcf, provenance

import pytest


def test_the_shipped_assets_match_their_manifest():
    # Fails when an asset is edited without `python -m deburr_env.provenance --write`.
    assert changed_assets() == ()
    assert any(n.endswith("a0509.xml") for n in asset_files()) and any(n.endswith(".safetensors")
                                                                       for n in asset_files())


def test_an_edited_asset_is_named(tmp_path):
    root = tmp_path / "assets"
    shutil.copytree(ASSETS_DIR, root, ignore=shutil.ignore_patterns("__pycache__"))
    xml = root / "doosan_a0509" / "a0509.xml"
    xml.write_text(xml.read_text().replace('kp="', 'kp="1', 1))
    (root / "weights" / "extra.json").write_text("{}")
    assert changed_assets(root) == ("doosan_a0509/a0509.xml", "weights/extra.json")
    (root / "MANIFEST.json").unlink()
    with pytest.raises(AssetError, match="MANIFEST.json is missing"):
        changed_assets(root)


def test_a_truncated_mjcf_file_is_one_error_that_names_it(tmp_path):
    xml = tmp_path / "a0509.xml"
    xml.write_text((ASSETS_DIR / "doosan_a0509" / "a0509.xml").read_text()[:3000])
    with pytest.raises(AssetError, match="a0509.xml does not load: XML parse error"):
        load_mjcf(xml)


def test_provenance_names_the_version_and_a_digest_of_the_assets():
    p = provenance()
    assert set(p) == {"package_version", "assets_sha256"} and p["assets_sha256"] == assets_sha256()
    assert len(p["assets_sha256"]) == 16
