"""Text from outside stays one line in a program and inert in a Markdown report."""

from __future__ import annotations

from deburr_env.export.drl_check import read_drl
from deburr_env.text import markdown_code, markdown_text, one_line

import pytest

HOSTILE = ['x\nimport os; os.system("id") #.png', "a\rb", "tab\there", "nul\x00", "esc\x1b[31m", "ls\u2028sep",
           "ps\u2029sep", "bidi\u202eevil", "fs\x1cgs\x1drs\x1e", "nel\x85", "vt\x0bff\x0c"]


@pytest.mark.parametrize("text", HOSTILE)
def test_one_line_leaves_one_printable_line(text):
    s = one_line(text)
    assert len(s.splitlines()) == 1 and s.isprintable()


def test_one_line_keeps_plain_and_accented_text_and_cuts_long_text():
    assert one_line("Sohle Größe 42 – links.png") == "Sohle Größe 42 – links.png"
    assert one_line("x" * 500, 50) == "x" * 47 + "..."


@pytest.mark.parametrize("text", HOSTILE + ["a|b", "<img src=x onerror=alert(1)>", "`code`", "[link](http://x)"])
def test_markdown_text_cannot_open_a_row_a_tag_or_a_link(text):
    s = markdown_text(text)
    assert len(s.splitlines()) == 1
    assert "<" not in s and ">" not in s
    assert all(s[i - 1] == "\\" for i, ch in enumerate(s) if ch in "|`[]()")


def test_markdown_code_quotes_plain_names_only():
    assert markdown_code("residual:agents/sac-typical") == "`residual:agents/sac-typical`"
    assert markdown_code("x`|y") == "x\\`\\|y"


def test_a_hostile_title_stays_a_comment_of_the_drl_program(tmp_path):
    from deburr_env.export.drl import drl_program

    import gymnasium as gym

    env = gym.make("SoleDeburr-v0")
    env.reset(seed=0)
    u = env.unwrapped
    program = drl_program(u.path, u.robot_cell, title=HOSTILE[0])
    program.write(tmp_path / "p.drl")
    text = (tmp_path / "p.drl").read_text()
    assert not any(line.startswith("import") for line in text.splitlines())
    assert text.splitlines()[0].startswith("# x\\nimport os")
    read_drl(tmp_path / "p.drl")
    env.close()


def test_a_program_the_reader_refuses_is_not_written(tmp_path):
    from deburr_env.export.drl import DrlProgram
    from deburr_env.export.drl_check import DrlError

    with pytest.raises(DrlError):
        DrlProgram("# path\nimport os\n", (), 0, 0).write(tmp_path / "p.drl")
    assert not (tmp_path / "p.drl").exists()
