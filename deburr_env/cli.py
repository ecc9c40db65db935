"""What every SoleDeburr command shares: help that shows defaults, ``--version``, one-line errors.

Each console script builds its parser with :func:`make_parser` and runs its
body through :func:`run`; a :class:`~deburr_env.exceptions.DeburrError` (a bad
value, a missing file, weights that do not fit) then prints as one
``PROG: error: ...`` line with exit status 2, as argparse does for bad
arguments, instead of a traceback. Heavy modules are imported inside the
commands' bodies, so ``--help`` answers at once.
"""

from __future__ import annotations

import argparse
from typing import Callable

from deburr_env import __version__
from deburr_env.exceptions import DeburrError

__all__ = ["make_parser", "run"]


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in every option's help, and the module docstring's layout kept."""


def make_parser(prog: str, doc: str | None) -> argparse.ArgumentParser:
    """A parser for command ``prog`` described by a module docstring (first line: summary; rest: usage)."""
    parser = argparse.ArgumentParser(prog=prog, description=(doc or "").strip(), formatter_class=_HelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s (sole-deburr) {__version__}")
    return parser


def run(parser: argparse.ArgumentParser, body: Callable[[argparse.Namespace], None],
        argv: list[str] | None = None) -> None:
    """Parse ``argv`` and call ``body(args)``; a DeburrError or a missing input file exits 2 with one line."""
    args = parser.parse_args(argv)
    try:
        body(args)
    except (DeburrError, FileNotFoundError) as exc:
        parser.exit(2, f"{parser.prog}: error: {exc}\n")

