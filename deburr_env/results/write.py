"""``deburr-figures pages``: write the pages of ``docs/results/`` from the stored rows.

    deburr-figures pages [--docs docs] [--check]

Each page has a source, ``docs/results/src/<page>.md``: the words people write (how a figure is
measured, what it means, what was missed), and a line ``{{ KIND PATH }}`` wherever a table goes.
The command replaces each such line by the table of the result file ``docs/PATH`` (a
:mod:`~deburr_env.results.tables` function; ``leaderboard`` is ``deburr-bench``'s own) and by the
line that names the file, its command, its machine and its date, and writes
``docs/results/<page>.md`` and the index ``docs/results/README.md``; in the repository's README, the
block between ``<!-- headline: KIND PATH -->`` and ``<!-- /headline -->`` too. ``--check`` writes nothing
and fails, naming them, when a page differs from what its rows give: a test runs it, so a page
and its rows never disagree. Nothing here measures: rerun the command a line names to refresh
its rows, then this.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Callable

from deburr_env.benchmark.report import results_markdown
from deburr_env.cli import make_parser, run
from deburr_env.exceptions import ConfigError
from deburr_env.results import cell_tables
from deburr_env.results import perception_light as light_tables
from deburr_env.results import tables as t

__all__ = ["TABLE_KINDS", "main", "render_page", "render_pages", "render_readme"]

_DIRECTIVE = re.compile(r"^\{\{\s*([a-z-]+)((?:\s+[^\s}]+)+)\s*\}\}\s*$")
_GENERATED = "<!-- Written by `deburr-figures pages` from src/{name}.md and the rows it names: edit those. -->"


def _lfd(results: dict) -> str:
    """The pose figures with the thesis' ADD-S beside them."""
    from deburr_env.lfd.commands import THESIS_ADD_S

    return t.lfd_table(results, THESIS_ADD_S)


def _paired(results: dict, baseline: str) -> str:
    """The paired differences of a leaderboard's rows to one of its planners (``{{ paired PATH PLANNER }}``)."""
    from deburr_env.benchmark.compare import paired_differences, paired_table

    if baseline not in {r["planner"] for r in results["rows"]}:
        raise ConfigError(f"{{{{ paired ... {baseline} }}}}: no planner {baseline!r} in those rows")
    return paired_table(paired_differences(results["rows"], baseline))


#: Kind -> the table of the parsed file(s) a page's ``{{ KIND PATH }}`` line names.
_TABLES: dict[str, Callable[..., str]] = {
    "leaderboard": results_markdown, "paired": _paired, "perception": t.perception_tables,
    "matching": lambda record: t.matching_table(record["summary"]), "paths": t.paths_table,
    "paths-paired": t.paths_paired_table, "record": t.record_tables, "env": t.env_table, "reclamp": t.reclamp_tables,
    "noise": t.noise_table, "lfd": _lfd, "lfd-sets": t.lfd_sets_table, "summary": t.summary_table,
    "reset-timing": t.reset_timing_table, "memory": t.memory_table, "task-rank": t.task_rank_table,
    "task-search": t.task_search_table, "task-probe": t.task_probe_table, "task-noise": t.task_noise_table,
    "cells": cell_tables.cells_table, "in-cell": cell_tables.in_cell_table,
    "refiner-boxes": light_tables.refiner_boxes_table, "light": light_tables.light_table}
#: The kinds of table a page's ``{{ KIND PATH }}`` line may name.
TABLE_KINDS = tuple(_TABLES)
#: The kinds whose last argument is a name, not a file: ``{{ paired PATH PLANNER }}``.
_NAMED_LAST = ("paired",)


def _provenance(docs: Path) -> dict[str, dict]:
    import yaml

    path = docs / "results" / "provenance.yaml"
    if not path.is_file():
        return {}
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must map result files to their command, machine and date")
    return data


def _origin(rel: str, data, recorded: dict[str, dict]) -> dict[str, str]:
    from deburr_env.results.record import PROVENANCE_KEYS

    own = data if isinstance(data, dict) else {}
    origin = {k: own.get(k) or recorded.get(rel, {}).get(k) for k in PROVENANCE_KEYS}
    missing = [k for k, v in origin.items() if not v]
    if missing:
        raise ConfigError(f"docs/{rel} does not say its {', '.join(missing)}: add them to "
                          "docs/results/provenance.yaml (or rerun the command, which writes them)")
    return origin


def _load(kind: str, rel: str, docs: Path) -> tuple[str, object]:
    """The file a directive names (a leaderboard's folder means its results.json), relative and parsed."""
    path = docs / rel
    if kind in ("leaderboard", "paired") and path.is_dir():
        path, rel = path / "results.json", f"{rel.rstrip('/')}/results.json"
    if not path.is_file():
        raise ConfigError(f"{{{{ {kind} {rel} }}}} names docs/{rel}, which does not exist")
    try:
        return rel, json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"docs/{rel} is not JSON ({exc}); rerun the command that writes it") from None


def _table(kind: str, rels: list[str], docs: Path, recorded: dict[str, dict], link: str = "../") -> str:
    """The table of a ``{{ KIND PATH [PATH ...] }}`` line (the paths are the table's arguments, in order) and
    the line naming each file's command, machine and date."""
    from deburr_env.text import one_line

    if kind not in TABLE_KINDS:
        raise ConfigError(f"unknown table kind {kind!r} in {{{{ {kind} {' '.join(rels)} }}}}; the kinds: "
                          f"{list(TABLE_KINDS)}")
    table = _TABLES[kind]
    names = rels[-1:] if kind in _NAMED_LAST else []
    rels = rels[:-1] if names else rels
    loaded = [_load(kind, rel, docs) for rel in rels]
    try:
        body = table(*[data for _, data in loaded], *names)
    except (KeyError, TypeError, IndexError) as exc:
        raise ConfigError(f"{{{{ {kind} {' '.join(rels)} }}}}: the file does not hold a {kind} result "
                          f"({type(exc).__name__}: {exc})") from None
    sources = []
    for rel, data in loaded:
        origin = _origin(rel, data, recorded)
        command = one_line(origin["command"], 1000).replace("`", "'")  # code span: nothing in it is active
        sources.append(f"[`{rel}`]({link}{rel}) · `{command}` · {one_line(origin['machine'])} · "
                       f"{one_line(origin['date'])}")
    return body.rstrip() + "\n\n" + "\n".join(f"*Rows: {s}*" + ("  " if i < len(sources) - 1 else "")
                                            for i, s in enumerate(sources))


def render_page(name: str, source: str, docs: Path, recorded: dict[str, dict] | None = None) -> str:
    """The page ``name`` from its source text: every ``{{ KIND PATH }}`` line replaced by its table."""
    recorded = _provenance(docs) if recorded is None else recorded
    out = [_GENERATED.format(name=name), ""]
    for line in source.splitlines():
        m = _DIRECTIVE.match(line)
        out.append(_table(m.group(1), m.group(2).split(), docs, recorded) if m else line)
    return "\n".join(out).rstrip() + "\n"


_HEADLINE = re.compile(r"(<!-- headline: ([a-z-]+)((?: [^\s>]+)+) -->\n)(.*?)(<!-- /headline -->)", re.S)


def render_readme(text: str, docs: Path, recorded: dict[str, dict] | None = None) -> str:
    """The repository's README with each ``<!-- headline: KIND PATH -->`` ... ``<!-- /headline -->`` block
    written again from its rows (links relative to the repository's root)."""
    recorded = _provenance(docs) if recorded is None else recorded

    def block(m: re.Match) -> str:
        return m.group(1) + _table(m.group(2), m.group(3).split(), docs, recorded, "docs/") + "\n" + m.group(5)

    return _HEADLINE.sub(block, text)


def _title(source: str) -> str:
    return next((line.lstrip("# ").strip() for line in source.splitlines() if line.startswith("# ")), "")


def render_pages(docs: Path) -> dict[Path, str]:
    """Every page and the index, path -> text, from ``docs/results/src/*.md`` and the rows they name."""
    src = docs / "results" / "src"
    if not src.is_dir():
        raise ConfigError(f"{src} does not exist: run from the repository's root, or give --docs")
    recorded = _provenance(docs)
    pages, index = {}, ["<!-- Written by `deburr-figures pages`: edit src/. -->", "", "# Results", "",
                        "One page a subject, each table written from the rows it names (file, command, "
                        "machine, date). Refresh: rerun the command, then `deburr-figures pages`.", "",
                        "| page | subject |", "|---|---|"]
    for path in sorted(src.glob("*.md")):
        source = path.read_text()
        pages[docs / "results" / path.name] = render_page(path.stem, source, docs, recorded)
        index.append(f"| [{path.stem}]({path.name}) | {_title(source)} |")
    pages[docs / "results" / "README.md"] = "\n".join(index) + "\n"
    readme = docs.parent / "README.md"
    if readme.is_file() and _HEADLINE.search(readme.read_text()):
        pages[readme] = render_readme(readme.read_text(), docs, recorded)
    return pages


def _write(args: argparse.Namespace) -> None:
    if not args.docs.is_dir():
        raise ConfigError(f"--docs {args.docs} is not a folder: give the repository's docs/ folder")
    pages = render_pages(args.docs)
    stale = [p for p, text in pages.items() if not p.is_file() or p.read_text() != text]
    if args.check:
        if stale:
            raise ConfigError(f"{len(stale)} page(s) differ from their rows: {', '.join(map(str, stale))}; "
                              "run deburr-figures pages")
        print(f"{len(pages)} pages agree with their rows")
        return
    for p in stale:
        p.write_text(pages[p])
    print(f"wrote {len(stale)} of {len(pages)} pages in {args.docs / 'results'}")


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures pages", __doc__)
    parser.add_argument("--docs", type=Path, default=Path("docs"), help="the repository's docs/ folder")
    parser.add_argument("--check", action="store_true", help="write nothing; fail where a page is stale")
    run(parser, _write, argv)
