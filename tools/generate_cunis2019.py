"""Regenerate the built-in corrected fit, ``gtm_gym/aero/data/cunis2019.csv``.

The table is the project's own importer's output (:func:`gtm_gym.aero.gtmpw.parse_gtmpw`) on the
GTMpw v2 listing, stored in the project's table format under a provenance header. Run from the
repository root::

    python tools/generate_cunis2019.py ../shared/reference/gtmpw/v2

``--check`` compares instead of writing (exit 1 if the shipped file differs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gtm_gym.aero.gtmpw import parse_gtmpw
from gtm_gym.aero.model import CUNIS2019_PROVENANCE, builtin_path
from gtm_gym.aero.table import write_text_atomic


def render(listing: str | Path) -> str:
    """The shipped file's text: provenance header, then the table as the importer reads it."""
    header = "".join(f"# {line}\n" if line else "#\n" for line in CUNIS2019_PROVENANCE)
    return header + parse_gtmpw(listing).to_csv()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("listing", help="folder with the GTMpw v2 fullenvelope_{xzm,yln}.m files")
    p.add_argument("--check", action="store_true", help="compare with the shipped file")
    args = p.parse_args(argv)
    text = render(args.listing)
    target = builtin_path("cunis2019")
    if args.check:
        same = target.read_text(encoding="utf-8") == text
        print(f"{target}: {'up to date' if same else 'DIFFERS from the importer output'}")
        return 0 if same else 1
    write_text_atomic(target, text)
    print(f"wrote {target} ({text.count(chr(10))} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
