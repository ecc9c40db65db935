"""Where a stored result came from: the command that wrote it, the machine and the date.

Every page of ``docs/results/`` names these for each table; a result file carries them itself
(the fields of :func:`provenance_fields`), or ``docs/results/provenance.yaml`` records them for the
files written before the fields existed.
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import sys
from datetime import datetime, timezone
from pathlib import Path

__all__ = ["PROVENANCE_KEYS", "command_line", "machine", "provenance_fields", "table", "write_record"]

#: The fields a stored result names its origin by.
PROVENANCE_KEYS = ("command", "machine", "date")


def machine() -> str:
    """The machine in a few words: architecture, cores and memory, e.g. ``"x86_64, 2 cores, 24 GiB"``."""
    words = [platform.machine() or "unknown", f"{os.cpu_count()} cores"]
    try:
        words.append(f"{round(os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES') / 2**30)} GiB")
    except (ValueError, OSError, AttributeError):  # not on every platform
        pass
    return ", ".join(words)


def command_line(prog: str, argv: list[str] | None) -> str:
    """The command as typed: ``prog`` and its arguments (``sys.argv``'s when ``argv`` is None), shell-quoted."""
    args = shlex.join(sys.argv[1:] if argv is None else argv)
    return f"{prog} {args}" if args else prog  # prog may hold a space: "deburr-figures paths"


def provenance_fields(command: str) -> dict[str, str]:
    """The fields a result file names its origin by: ``command``, ``machine`` and ``date`` (UTC, ISO)."""
    return {"command": command, "machine": machine(), "date": datetime.now(timezone.utc).date().isoformat()}


def table(columns: list[str], rows: list[list[str]], title: str = "") -> dict:
    """One table of a record: its column names, its rows (each cell as printed) and a title line."""
    if any(len(r) != len(columns) for r in rows):
        raise ValueError(f"every row needs {len(columns)} cells ({columns})")
    return {"title": title, "columns": list(columns), "rows": [[str(c) for c in r] for r in rows]}


def write_record(path: Path, command: str, tables: list[dict]) -> None:
    """Write a command's tables with where they came from (``docs/results`` pages show them as they are).

    The file is written whole or not at all (a temporary file renamed over it).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({**provenance_fields(command), "tables": tables}, indent=1, ensure_ascii=False) + "\n")
    tmp.replace(path)
