"""Trained weights: safetensors files with a JSON manifest (command, data seeds, metrics, sha256).

Loading never executes code from the file (safetensors holds tensors only)
and checks the file against the manifest's sha256 first.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from deburr_env.exceptions import WeightsError
from deburr_env.paths import WEIGHTS_DIR

import torch
from safetensors.torch import load_file, save_file

__all__ = ["load_weights", "manifest_path", "save_weights", "shipped_weights", "training_out_dir", "weights_from"]


def shipped_weights(name: str) -> Path:
    """The shipped weights file ``name`` (e.g. ``"segmenter.safetensors"``) in the package's assets."""
    return WEIGHTS_DIR / name


def weights_from(folder: Path | None, name: str) -> Path:
    """``folder/name`` when ``folder`` holds it (weights you trained), else the shipped file ``name``."""
    if folder is not None:
        if not Path(folder).is_dir():
            raise WeightsError(f"weights folder {folder} does not exist")
        if (Path(folder) / name).is_file():
            return Path(folder) / name
    return shipped_weights(name)


def training_out_dir(out: Path | None, install: bool, run_name: str) -> Path:
    """Where a training command writes: ``out``, else ``runs/<run_name>``; the shipped folder only with ``install``.

    Raises:
        ConfigError: ``out`` is the shipped weights folder without ``install``, or both are given.
    """
    from deburr_env.exceptions import ConfigError

    if install:
        if out is not None:
            raise ConfigError("--install writes into the shipped weights folder; drop --out")
        return WEIGHTS_DIR
    out = Path(out) if out is not None else Path("runs") / run_name
    if out.resolve() == WEIGHTS_DIR.resolve():
        raise ConfigError(f"{out} holds the shipped weights; pass --install (and no --out) to overwrite them")
    return out


def manifest_path(path: Path) -> Path:
    """The manifest beside a weights file: ``name.safetensors`` -> ``name.json``."""
    return path.with_suffix(".json")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def save_weights(path: Path, module: torch.nn.Module, manifest: dict) -> Path:
    """Write ``module``'s state as safetensors and its manifest (sha256 added) beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().contiguous().cpu() for k, v in module.state_dict().items()}
    save_file(state, str(path))
    manifest = dict(manifest, file=path.name, sha256=_sha256(path))
    manifest_path(path).write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return path


def load_weights(module: torch.nn.Module, path: Path | str) -> dict:
    """Load ``path`` into ``module``; return the manifest.

    ``path`` is taken as given (a relative path from the working directory);
    the shipped files are :func:`shipped_weights`, which the stages use by default.

    Raises :class:`WeightsError` when the file or its manifest is missing, the
    checksum does not match (a corrupt or replaced file), or the tensors do
    not fit the network.
    """
    path = Path(path)
    mpath = manifest_path(path)
    if not path.is_file():
        raise WeightsError(f"weights file {path} not found; train it (see its manifest's command) or restore it")
    if not mpath.is_file():
        raise WeightsError(f"manifest {mpath} missing beside {path.name}; weights must ship with their manifest")
    try:
        manifest = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise WeightsError(f"manifest {mpath} is not valid JSON ({exc}); restore it with its weights") from None
    if not isinstance(manifest, dict):
        raise WeightsError(f"manifest {mpath} must be a JSON object, got {type(manifest).__name__}")
    if _sha256(path) != manifest.get("sha256"):
        raise WeightsError(f"{path} does not match the sha256 in {mpath.name}: the file is corrupt or was replaced")
    try:
        module.load_state_dict(load_file(str(path)))
    except Exception as exc:  # wrong architecture or truncated tensors
        raise WeightsError(f"{path} does not fit {type(module).__name__}: {exc}") from None
    return manifest
