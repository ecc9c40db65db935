"""A checkpoint this user's ``deburr-train`` wrote, told apart from any other before it is unpickled.

Stable-Baselines3 saves a model and its ``VecNormalize`` as pickles, and loading a pickle runs
whatever it holds: a run folder someone else planted (or a copy from another machine) must never
be resumed. So every checkpoint gets a seal: ``SEAL.json`` lists the sha256 of each file the
checkpoint holds, with an HMAC-SHA256 of that list keyed by a secret of this user's
(``$XDG_CONFIG_HOME/sole-deburr/checkpoint.key``, made on first use, readable by its owner only).
Resuming checks the seal first: a file added, changed or missing, or a seal made with another key,
and the run is refused before anything is read.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
from pathlib import Path

from deburr_env.exceptions import ConfigError

__all__ = ["SEAL_NAME", "check_seal", "key_path", "write_seal"]

#: The seal's file name in a checkpoint folder.
SEAL_NAME = "SEAL.json"


def key_path() -> Path:
    """Where this user's checkpoint key lives."""
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "sole-deburr" / "checkpoint.key"


def _key() -> bytes:
    path = key_path()
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
        except FileExistsError:
            pass  # another run made it just now
        else:
            with os.fdopen(fd, "w") as f:
                f.write(secrets.token_hex(32))
    key = path.read_text().strip()
    if len(key) < 32:
        raise ConfigError(f"the checkpoint key {path} is damaged: delete it (runs sealed with it can then no "
                          "longer be resumed)")
    return key.encode()


def _digest(files: dict[str, str]) -> str:
    return hmac.new(_key(), json.dumps(files, sort_keys=True).encode(), hashlib.sha256).hexdigest()


def _files(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())
            if p.is_file() and p.name != SEAL_NAME and not p.name.endswith(".tmp")}


def write_seal(folder: Path) -> None:
    """Seal the checkpoint in ``folder`` as it is now (replaced whole: a stop mid-write keeps the last seal)."""
    files = _files(folder)
    tmp = folder / (SEAL_NAME + ".tmp")
    tmp.write_text(json.dumps({"files": files, "hmac": _digest(files)}, indent=1, sort_keys=True))
    os.replace(tmp, folder / SEAL_NAME)


def check_seal(folder: Path) -> None:
    """Refuse a checkpoint that this user's ``deburr-train`` did not write as it is.

    Raises:
        ConfigError: No seal, a seal of another key, or files added, changed or missing since.
    """
    refuse = (f"refusing to resume from {folder}: resuming unpickles the checkpoint, which would run any code it "
              "holds, so only checkpoints this user's deburr-train wrote and sealed are resumed; ")
    seal_file = folder / SEAL_NAME
    if seal_file.is_symlink() or not seal_file.is_file():
        raise ConfigError(refuse + f"it has no {SEAL_NAME} (written by an earlier version or by someone else). "
                          "Start over in another --out")
    try:
        seal = json.loads(seal_file.read_text())
        files, mac = dict(seal["files"]), str(seal["hmac"])
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        raise ConfigError(refuse + f"its {SEAL_NAME} is unreadable. Start over in another --out") from None
    if not hmac.compare_digest(mac, _digest(files)):
        raise ConfigError(refuse + f"its {SEAL_NAME} was not made with this user's key ({key_path()}). "
                          "Start over in another --out")
    now = {p.name: p for p in folder.iterdir() if p.name != SEAL_NAME and not p.name.endswith(".tmp")}
    if any(p.is_symlink() or not p.is_file() for p in now.values()):
        raise ConfigError(refuse + "it holds links or folders. Start over in another --out")
    changed = sorted(n for n in set(files) | set(now)
                     if n not in now or n not in files or hashlib.sha256(now[n].read_bytes()).hexdigest() != files[n])
    if changed:
        raise ConfigError(refuse + f"{', '.join(changed)} changed since it was sealed. Start over in another --out")
