"""What every SoleDeburr command shares: help that shows defaults, ``--version``, one-line errors.

Each console script builds its parser with :func:`make_parser` and runs its
body through :func:`run`; a :class:`~deburr_env.exceptions.DeburrError` (a bad
value, a missing file, weights that do not fit) then prints as one
``PROG: error: ...`` line with exit status 2, as argparse does for bad
arguments, instead of a traceback. Heavy modules are imported inside the
commands' bodies, so ``--help`` answers at once.

Every integer option is bounded when it is parsed (:func:`bounded_int`): a seed (an option whose
name ends in ``seed``) from 0 to :data:`~deburr_env.validation.MAX_SEED`, any other count from 0 to
:data:`MAX_COUNT`; its help says so. Options with a tighter floor (``--workers`` >= 1) check it with
:func:`check_counts`.
"""

from __future__ import annotations

import argparse
from typing import Callable

from deburr_env import __version__
from deburr_env.exceptions import DeburrError

__all__ = ["MAX_COUNT", "bounded_int", "check_counts", "check_out_dir", "make_parser", "run"]

#: The largest count an integer option takes (episodes, steps, images, ...): far beyond any run, short of a
#: number that would start a run nobody meant.
MAX_COUNT = 10**9


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in every option's help, and the module docstring's layout kept."""


def bounded_int(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse ``type``: the text as an integer in ``[lo, hi]``, else a one-line error naming the option."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be an integer from {lo} to {hi}, got {text}")
        return value

    parse.__name__ = "integer"  # argparse names the type in "invalid integer value" messages
    return parse


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose plain ``type=int`` options are bounded (module docstring), and whose errors are one
    ``PROG: error:`` line like the commands' own (argparse's usage block is what ``--help`` is for)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def add_argument(self, *names, **kwargs):
        if kwargs.get("type") is int:
            from deburr_env.validation import MAX_SEED

            long_name = max(names, key=len).lstrip("-") if names else ""
            seed = long_name.replace("-", "_").endswith("seed")
            kwargs["type"] = bounded_int(0, MAX_SEED if seed else MAX_COUNT)
            if kwargs.get("help") not in (None, argparse.SUPPRESS):
                kwargs["help"] += "; 0 to 2^63 - 1" if seed else "; 0 to 10^9"
        return super().add_argument(*names, **kwargs)


def check_out_dir(option: str, out) -> None:
    """Make the output folder ``out`` of option ``option`` (``"--out"``) and write into it once, before any work.

    Raises:
        ConfigError: naming the option and why the folder cannot be written (not after minutes of work).
    """
    from pathlib import Path

    from deburr_env.exceptions import ConfigError

    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"cannot write into {option} {out}: {exc.strerror or exc}; give a folder you can "
                          "write") from None


def make_parser(prog: str, doc: str | None) -> argparse.ArgumentParser:
    """A parser for command ``prog`` described by a module docstring (first line: summary; rest: usage)."""
    parser = _Parser(prog=prog, description=(doc or "").strip(), formatter_class=_HelpFormatter)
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

