"""The README's and the usage guide's Python snippets run as written, one after the other (as a reader would
paste them)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _run_snippets(doc: Path, tmp_path: Path, at_least: int) -> None:
    blocks = re.findall(r"```python\n(.*?)```", doc.read_text(), re.S)
    assert len(blocks) >= at_least
    script = []
    for block in blocks:
        first = block.splitlines()[0]
        if first.startswith("# ") and first.endswith(".py"):  # a file the reader saves, then imports
            (tmp_path / first[2:]).write_text(block)
            script.append(f"import {first[2:-3]}")
        else:
            script.append(block)
    script.append("print('README snippets ok')")
    (tmp_path / "snippets.py").write_text("\n".join(script))
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    out = subprocess.run([sys.executable, "snippets.py"], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "README snippets ok" in out.stdout
    assert (tmp_path / "path.drl").is_file()


def test_readme_python_snippets_run_in_order(tmp_path):
    _run_snippets(REPO / "README.md", tmp_path, 4)


def test_the_usage_guide_s_snippets_run_in_order(tmp_path):
    _run_snippets(REPO / "docs" / "using.md", tmp_path, 8)
