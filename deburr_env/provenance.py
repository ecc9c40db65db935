"""Which model produced a result: the package version and the sha256 of the assets in use.

The assets folder ships ``MANIFEST.json``: the sha256 of every MJCF file and every weights file
(README, LICENSE and CHANGELOG files do not count). :func:`check_assets` runs when the cell is
built: an asset that does not match is named in one warning (a research edit is allowed, a silent
one is not), and :func:`assets_sha256` (a digest of the files as they are) goes into every
benchmark row and agent manifest, so results of other assets never mix with these.

    python -m deburr_env.provenance --write   # after a deliberate edit of an asset: record it
"""

from __future__ import annotations

import functools
import hashlib
import json
import warnings
from pathlib import Path

from deburr_env import __version__
from deburr_env.exceptions import DeburrError
from deburr_env.paths import ASSETS_DIR

__all__ = ["ASSET_MANIFEST", "AssetError", "AssetWarning", "asset_files", "assets_sha256", "changed_assets",
           "check_assets",
           "load_mjcf", "provenance"]

#: The shipped assets' sha256 file, beside them.
ASSET_MANIFEST = ASSETS_DIR / "MANIFEST.json"
_COUNTED = (".xml", ".safetensors", ".json", ".stl", ".obj", ".png")


class AssetError(DeburrError):
    """A shipped asset is missing or does not parse."""


class AssetWarning(UserWarning):
    """An asset differs from the one shipped with this version."""


def asset_files(root: Path = ASSETS_DIR) -> dict[str, str]:
    """``{relative path: sha256}`` of every counted file under ``root`` (the manifest itself excluded)."""
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and p.suffix in _COUNTED and p != root / ASSET_MANIFEST.name and "__pycache__" not in p.parts:
            out[p.relative_to(root).as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


@functools.lru_cache(maxsize=1)
def assets_sha256() -> str:
    """One sha256 over every asset file in use (names and contents), the first 16 hex digits."""
    digest = hashlib.sha256(json.dumps(asset_files(), sort_keys=True).encode()).hexdigest()
    return digest[:16]


def provenance() -> dict[str, str]:
    """``{"package_version", "assets_sha256"}``, for a results row or a manifest."""
    return {"package_version": __version__, "assets_sha256": assets_sha256()}


def changed_assets(root: Path = ASSETS_DIR) -> tuple[str, ...]:
    """The counted files under ``root`` that differ from (or are missing in, or are new to) its ``MANIFEST.json``.

    Raises:
        AssetError: ``root`` has no readable ``MANIFEST.json``.
    """
    try:
        shipped = json.loads((root / ASSET_MANIFEST.name).read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise AssetError(f"{root / ASSET_MANIFEST.name} is missing or unreadable ({exc}): the assets cannot be "
                         "checked; reinstall the package") from None
    now = asset_files(root)
    return tuple(sorted(n for n in set(shipped) | set(now) if shipped.get(n) != now.get(n)))


@functools.lru_cache(maxsize=1)
def check_assets() -> tuple[str, ...]:
    """:func:`changed_assets` of the assets in use, warned about once a process (:class:`AssetWarning`)."""
    changed = changed_assets()
    if changed:
        warnings.warn(f"assets differ from those shipped with sole-deburr {__version__}: {', '.join(changed)} "
                      f"(results record assets_sha256 {assets_sha256()}; restore the files, or record a deliberate "
                      "edit with python -m deburr_env.provenance --write)", AssetWarning, stacklevel=2)
    return changed


def load_mjcf(path: Path):
    """``mujoco.MjSpec.from_file(path)`` with the assets checked, and a broken file named with the fix."""
    import mujoco

    check_assets()
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:  # mujoco's XML and schema errors
        raise AssetError(f"the asset {path} does not load: {str(exc).strip().splitlines()[0]}; restore it "
                         "(reinstall the package, or git checkout the file)") from None


def write_manifest() -> Path:
    """Record the assets as they are now in :data:`ASSET_MANIFEST`."""
    ASSET_MANIFEST.write_text(json.dumps({"package_version": __version__, "files": asset_files()}, indent=1) + "\n")
    return ASSET_MANIFEST


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python -m deburr_env.provenance --write")
    print(write_manifest())
