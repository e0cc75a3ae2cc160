"""Write README's results table from the committed run folders (``--check``: only say whether it is current).

    python scripts/readme_table.py            # rewrite the block between the README's markers
    python scripts/readme_table.py --check    # exit 1 when README's table and the run folders disagree
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from arcs.reports.readme_table import current_block, readme_table, replace_block

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    readme = ROOT / "README.md"
    text = readme.read_text()
    table = readme_table(ROOT)
    if args.check:
        if current_block(text) != table:
            print("README's results table is out of date: run python scripts/readme_table.py", file=sys.stderr)
            return 1
        print("README's results table matches the run folders")
        return 0
    readme.write_text(replace_block(text, table))
    print(f"wrote the results table into {readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
