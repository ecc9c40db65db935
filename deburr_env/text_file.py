"""Read a user's text or YAML file: a missing file, a folder, a binary or oversized file, or bad YAML
is one :class:`~deburr_env.exceptions.ConfigError` that names the file and what was expected."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from deburr_env.exceptions import ConfigError

__all__ = ["MAX_TEXT_BYTES", "read_text", "read_yaml"]

#: Largest configuration or outline file read [bytes].
MAX_TEXT_BYTES = 16 * 2**20


def read_text(path: str | Path, what: str) -> str:
    """The UTF-8 text of ``path``, ``what`` (e.g. ``"hyperparameter file"``) naming it in errors."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{what} {path} is a folder: give the file")
    if not path.is_file():
        raise ConfigError(f"{what} {path} not found")
    size = path.stat().st_size
    if size > MAX_TEXT_BYTES:
        raise ConfigError(f"{what} {path} is {size / 2**20:.0f} MiB: larger than any {what} "
                          f"({MAX_TEXT_BYTES // 2**20} MiB at most)")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {path} is not UTF-8 text (byte {exc.start}): a binary file?") from None


def read_yaml(path: str | Path, what: str) -> Any:
    """The YAML document in ``path`` (``yaml.safe_load``: no Python objects are built)."""
    import yaml

    text = read_text(path, what)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{what} {path} is not valid YAML (not a YAML file at all?): {exc}") from None
