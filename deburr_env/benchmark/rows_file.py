"""``rows.jsonl``: a benchmark run's finished episodes, one JSON row a line, appended as each finishes.

One run at a time writes the file (an exclusive lock on ``.rows.jsonl.lock`` beside it, released
when the process ends however it ends); the file is never a symbolic link; a last line cut short by a kill is
removed before the run appends (that episode runs again); every other line must be a row of this
run's settings and of these assets (:func:`~deburr_env.provenance.assets_sha256`), or the run
refuses the folder and says which line and why.
"""

from __future__ import annotations

import fcntl
import json
import os
import sys
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.provenance import assets_sha256

__all__ = ["ROWS_FILE", "RowsFile"]

#: File of finished episodes in ``--out``.
ROWS_FILE = "rows.jsonl"
_ROW_TYPES = {"planner": str, "seed": int, "suite": str, "failure": str}


class RowsFile:
    """A rows file, locked while the run is open (a context manager).

    Args:
        path: The file (``OUT/rows.jsonl``); its folder is created if missing.
        expect: The settings every row must carry, e.g. ``{"suite": "dev", "uncertainty": "none"}``;
            a row without a key counts as holding ``defaults[key]``.
        defaults: What a missing key meant in earlier versions' rows.
    """

    def __init__(self, path: Path, expect: dict, defaults: dict | None = None) -> None:
        self.path = Path(path)
        self.out, self.lock_path = self.path.parent, self.path.with_name(f".{self.path.name}.lock")
        self.expect, self.defaults = dict(expect), dict(defaults or {})
        self._lock: int | None = None
        self._sink = None

    def __enter__(self) -> RowsFile:
        self.out.mkdir(parents=True, exist_ok=True)
        for p in (self.path, self.lock_path):
            if p.is_symlink():
                raise ConfigError(f"{p} is a symbolic link: a run writes only files of its own --out; remove it "
                                  "or give another --out")
        fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise ConfigError(f"another run (pid {holder}) is writing to {self.path}: wait for it to end, or give "
                              "another --out") from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._lock = fd
        return self

    def __exit__(self, *exc) -> None:
        if self._sink is not None:
            self._sink.close()
            self._sink = None
        if self._lock is not None:
            os.close(self._lock)  # releases the lock
            self._lock = None

    def drop(self) -> None:
        """Start over: remove the finished rows (``--fresh``)."""
        self.path.unlink(missing_ok=True)

    def read(self) -> list[dict]:
        """The rows already there, checked; a cut-off last line is removed from the file first."""
        if self._lock is None:
            raise RuntimeError("RowsFile.read outside its with-block")
        if not self.path.is_file():
            return []
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            keep = data.rfind(b"\n") + 1
            with open(self.path, "r+b") as f:
                f.truncate(keep)
            print(f"{self.path}: removed a last line cut short by a stop (its episode runs again)", file=sys.stderr)
            data = data[:keep]
        rows = []
        for n, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
            if line.strip():
                rows.append(self._checked(line, n))
        return rows

    def _checked(self, line: str, n: int) -> dict:
        where = f"{self.path} line {n}"
        fix = "delete that line (its episode runs again) or start over with --fresh"
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"{where} is not a JSON row ({exc.msg}): {fix}") from None
        if not isinstance(row, dict):
            raise ConfigError(f"{where} is a JSON {type(row).__name__}, not a row: {fix}")
        for key, kind in _ROW_TYPES.items():
            value = row.get(key, self.defaults.get(key))
            if not isinstance(value, kind) or isinstance(value, bool):
                raise ConfigError(f"{where}: {key!r} must be a {kind.__name__}, got {value!r}: {fix}")
        for key, want in self.expect.items():
            have = row.get(key, self.defaults.get(key))
            if have != want:
                raise ConfigError(f"{where} holds a row with {key}={have!r}, not {want!r}: give another --out "
                                  "(or --fresh)")
        if row.get("assets_sha256") != assets_sha256():
            raise ConfigError(f"{where} comes from other assets (assets_sha256 {row.get('assets_sha256')!r}, these "
                              f"are {assets_sha256()!r}): its scores are not comparable; give another --out "
                              "(or --fresh)")
        return row

    def append(self, row: dict) -> None:
        """Write ``row`` as one line, flushed at once."""
        if self._sink is None:
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o644)
            self._sink = os.fdopen(fd, "a")
        self._sink.write(json.dumps(row) + "\n")
        self._sink.flush()
