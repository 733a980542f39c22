"""``python -m nnsmc_pin.commands.pages [--docs DIR] [--write] [PAGE ...]``: the pages against the runs.

Without ``--write`` it prints every number that differs, with the value to write, and exits 1 if
any does; with it, it writes the values into the pages. PAGE is a path under ``docs/``
(``paper/results.md``); all held pages by default. Long runs are cached (:mod:`.numbers`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nnsmc_pin.commands.pages import page_differences, pages, section_cached, write_page


def runnable(page: str, skip_long: bool = False) -> list[str]:
    """``page``'s section names, without the long ones not in the cache if ``skip_long``."""
    return [
        name
        for name, section in pages()[page].items()
        if not (skip_long and section.long and not section_cached(page, name))
    ]


def main(argv: list[str] | None = None) -> int:
    """Check or write the pages; the exit status."""
    parser = argparse.ArgumentParser(prog="python -m nnsmc_pin.commands.pages", description=__doc__)
    parser.add_argument("pages", nargs="*", help="pages under the docs folder (default: all held)")
    parser.add_argument("--docs", type=Path, default=Path("docs"), help="the docs folder (./docs)")
    parser.add_argument("--write", action="store_true", help="write the runs' values into the pages")
    parser.add_argument(
        "--skip-long", action="store_true", help="leave out the long sections that are not cached"
    )
    args = parser.parse_args(argv)
    known = pages()
    chosen = args.pages or list(known)
    unknown = [page for page in chosen if page not in known]
    if unknown:
        parser.error(f"no numbers are held for {unknown}; the held pages are {list(known)}")
    if not args.docs.is_dir():
        parser.error(f"--docs {args.docs}: no such folder; run from the repository or give --docs")
    wrong = 0
    for page in chosen:
        names = runnable(page, args.skip_long)
        left = [name for name in known[page] if name not in names]
        if left:
            print(f"{page}: left out (long, not cached): {', '.join(left)}")
        if args.write:
            changed = write_page(args.docs, page, names)
            print(f"{page}: {'written' if changed else 'unchanged'}")
            continue
        found = page_differences(args.docs, page, names)
        wrong += len(found)
        print("\n".join(found) if found else f"{page}: every number is what the runs give")
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
