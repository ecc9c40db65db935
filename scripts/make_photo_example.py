"""Write the example of ``deburr-plan`` into the repository's docs (``deburr_env.photo.example``).

    python scripts/make_photo_example.py [--seed 0] [--out docs/example_photo]

The same as ``deburr-plan --example DIR``; ``tests/photo/test_plan.py`` checks that the plan of
the written files is the path the env planned.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from deburr_env.photo.example import write_example


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("docs/example_photo"))
    args = parser.parse_args()
    print(write_example(args.out, args.seed))


if __name__ == "__main__":
    main()
