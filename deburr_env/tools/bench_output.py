"""What the figure-per-row benchmark commands share: their files and their Markdown table."""

from __future__ import annotations

import json
from pathlib import Path

from deburr_env.results.record import machine, provenance_fields
from deburr_env.results.tables import summary_table

__all__ = ["machine", "write_summary"]


def write_summary(out: Path, rows: list[dict], summary: dict, command: str) -> None:
    """Write ``rows.json`` and ``summary.json`` (with ``command``, the machine and the date) to ``out`` and print
    ``summary`` as a ``| figure | value |`` table."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "rows.json").write_text(json.dumps(rows, indent=1))
    (out / "summary.json").write_text(json.dumps({**summary, **provenance_fields(command)}, indent=1))
    print(summary_table(summary))
