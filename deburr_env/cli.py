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

__all__ = ["check_counts", "make_parser", "run"]


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in every option's help, and the module docstring's layout kept."""


def make_parser(prog: str, doc: str | None) -> argparse.ArgumentParser:
    """A parser for command ``prog`` described by a module docstring (first line: summary; rest: usage)."""
    parser = argparse.ArgumentParser(prog=prog, description=(doc or "").strip(), formatter_class=_HelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s (sole-deburr) {__version__}")
    return parser


def check_counts(args: argparse.Namespace, **minimum: int) -> None:
    """Refuse a count option below its minimum, e.g. ``check_counts(args, episodes=0, workers=1)``.

    Raises:
        ConfigError: naming the option (``--episodes``), its value and its minimum.
    """
    from deburr_env.exceptions import ConfigError

    for name, low in minimum.items():
        value = getattr(args, name)
        if value < low:
            raise ConfigError(f"--{name.replace('_', '-')} must be >= {low}, got {value}")


def run(parser: argparse.ArgumentParser, body: Callable[[argparse.Namespace], None],
        argv: list[str] | None = None) -> None:
    """Parse ``argv`` and call ``body(args)``; a bad input exits 2 with one ``PROG: error:`` line.

    Bad input is a :class:`~deburr_env.exceptions.DeburrError` (what the package checks and names) or
    an ``OSError`` of a path the user gave (missing, a folder, unreadable, a full disk). Any other
    exception is an input the package failed to check, or a bug: it is one line too, naming its type,
    and ``SOLE_DEBURR_TRACEBACK=1`` shows its traceback for a report.
    """
    import os

    from deburr_env.text import one_line

    args = parser.parse_args(argv)
    try:
        body(args)
    except (DeburrError, OSError) as exc:
        parser.exit(2, f"{parser.prog}: error: {one_line(exc, 2000)}\n")
    except Exception as exc:  # noqa: BLE001  (one line for users; the traceback on request)
        if os.environ.get("SOLE_DEBURR_TRACEBACK"):
            raise
        parser.exit(2, f"{parser.prog}: error: unexpected {type(exc).__name__}: {one_line(exc, 2000)} (if the "
                       "inputs are right this is a bug: rerun with SOLE_DEBURR_TRACEBACK=1 and report it)\n")

