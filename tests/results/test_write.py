"""The results pages: each one is what its rows give, and a page that disagrees with them fails here."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.results.write import main, render_page, render_pages

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_every_page_agrees_with_its_rows():
    stale = [str(p.relative_to(DOCS)) for p, text in render_pages(DOCS).items()
             if not p.is_file() or p.read_text() != text]
    assert not stale, f"pages that differ from their rows: {stale}; run deburr-figures pages"


def test_every_subject_has_its_page_and_every_page_names_where_its_rows_came_from():
    pages = render_pages(DOCS)
    names = {p.stem for p in pages}
    for subject in ("perception", "matching", "paths", "cutting", "cell_errors", "agents", "lfd", "exports", "ray"):
        assert subject in names, subject
    for path, text in pages.items():
        source = (DOCS / "results" / "src" / path.name)
        if path.name != "README.md" and "{{" in source.read_text():
            assert "*Rows: [`" in text, path.name  # the file, command, machine and date of each table


def test_each_stored_leaderboard_is_what_its_results_json_gives():
    from deburr_env.benchmark.report import results_markdown

    for results in sorted(DOCS.glob("bench_*/results.json")):
        md = results.with_name("results.md")
        assert md.read_text() == results_markdown(json.loads(results.read_text())), results.parent.name


@pytest.fixture()
def small_docs(tmp_path) -> Path:
    docs = tmp_path / "docs"
    (docs / "results" / "src").mkdir(parents=True)
    shutil.copy(DOCS / "noise" / "summary.json", docs / "noise.json")
    (docs / "results" / "provenance.yaml").write_text(
        "noise.json:\n  command: deburr-figures noise --seeds 20\n  machine: a test\n  date: 2026-12-20\n")
    (docs / "results" / "src" / "cutting.md").write_text("# Cutting\n\nWords.\n\n{{ noise noise.json }}\n\nMore.\n")
    return docs


def test_a_page_follows_its_rows_and_check_fails_on_a_stale_one(small_docs, capsys):
    main(["--docs", str(small_docs)])
    page = (small_docs / "results" / "cutting.md").read_text()
    assert "| zero | all |" in page and "`deburr-figures noise --seeds 20` · a test · 2026-12-20" in page
    main(["--docs", str(small_docs), "--check"])  # agrees: passes
    rows = json.loads((small_docs / "noise.json").read_text())
    rows[0]["gouge_mm2"] = 99.0
    (small_docs / "noise.json").write_text(json.dumps(rows))
    with pytest.raises(SystemExit) as exit_:
        main(["--docs", str(small_docs), "--check"])
    assert exit_.value.code == 2
    assert "cutting.md" in capsys.readouterr().err
    main(["--docs", str(small_docs)])
    assert "| 99.00 |" in (small_docs / "results" / "cutting.md").read_text()


@pytest.mark.parametrize("line, message", [
    ("{{ no-such-kind noise.json }}", "unknown table kind"),
    ("{{ noise missing.json }}", "does not exist"),
    ("{{ matching noise.json }}", "does not hold a matching result"),
    ("{{ paired noise.json oracle }}", "does not hold a paired result"),
])
def test_a_bad_line_names_the_problem(small_docs, line, message):
    with pytest.raises(ConfigError, match=message):
        render_page("x", line, small_docs)


def test_rows_that_do_not_say_where_they_came_from_are_refused(small_docs):
    (small_docs / "results" / "provenance.yaml").write_text("{}\n")
    with pytest.raises(ConfigError, match="does not say its command, machine, date"):
        render_page("x", "{{ noise noise.json }}", small_docs)


def test_a_corrupt_row_file_is_a_clear_error(small_docs):
    (small_docs / "noise.json").write_text("{not json")
    with pytest.raises(ConfigError, match="is not JSON"):
        render_page("x", "{{ noise noise.json }}", small_docs)


def test_the_refiner_boxes_table_reads_both_boxes_and_escapes_the_folder_name():
    from deburr_env.results.perception_light import refiner_boxes_table

    row = {"data": "data/my_*set*", "images": 3, "images_differing": 2, "pixels_differing_max": 7,
           "mean_iou_pct": {"tight": {"standard": 99.5}, "fixed": {"standard": 99.25}},
           "min_iou_pct": {"tight": {"standard": 98.0}, "fixed": {"standard": 97.5}},
           "ms_median": {"tight": 60.0, "fixed": 58.0}}
    text = refiner_boxes_table({"rows": [row]})
    assert "| standard | 99.500 / 99.250 | 98.00 / 97.50 |" in text
    assert "2 of 3 masks differ, by at most 7 px" in text and "data/my\\_\\*set\\*" in text
