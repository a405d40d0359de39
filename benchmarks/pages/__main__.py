"""python -m benchmarks.pages [--check]: regenerate (or check) the marked spans of every results page."""

from __future__ import annotations

import argparse
import sys

from . import REGISTRY, PageError, names_in, pages, refresh
from .core import ROOT


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 if a page is stale")
    args = ap.parse_args(argv)
    stale, used = [], set()
    for path in pages():
        text = path.read_text()
        used.update(names_in(text))
        try:
            new = refresh(text)
        except PageError as e:
            print(f"error: {path.relative_to(ROOT)}: {e}", file=sys.stderr)
            return 2
        if new != text:
            stale.append(path)
            if not args.check:
                path.write_text(new)
    unused = sorted(set(REGISTRY) - used)
    for name in unused:
        print(f"error: rendering {name!r} is registered but no page shows it", file=sys.stderr)
    for path in stale:
        print(f"{'stale' if args.check else 'rewrote'}: {path.relative_to(ROOT)}")
    return 1 if unused or (args.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
