"""
Copy the reliability table of the last test run into doc/reliability.md.

Every test run writes the rows it recorded to ``out/reliability.md`` (test/conftest.py);
this replaces the block between ``<!-- reliability:begin -->`` and
``<!-- reliability:end -->`` in doc/reliability.md (the README links it) with that table.
Run it after a full test run (a run of a few test files writes only their rows):

    .venv/bin/python -m pytest && .venv/bin/python tools/update_readme_reliability.py
"""

from __future__ import annotations

import argparse
from pathlib import Path
import re
import sys

ROOT = Path(__file__).resolve().parent.parent
BLOCK = re.compile(r'(<!-- reliability:begin -->\n).*?(<!-- reliability:end -->)', re.S)
HEADER = '| input or fault | tries | behaviour required | behaviour seen |'


def updated(readme: str, table: str) -> str:
    """Return ``readme`` with its reliability block replaced by ``table``."""
    if not table.startswith(HEADER + '\n'):
        raise ValueError(f'the table must start with its header line {HEADER!r}')
    if not table.endswith('\n'):
        table += '\n'
    found = BLOCK.findall(readme)
    if len(found) != 1:
        raise ValueError(f'the document must hold one reliability block, found {len(found)}')
    return BLOCK.sub(lambda m: m.group(1) + table + m.group(2), readme)


def main(argv: list[str] | None = None) -> int:
    """Replace the document's block with the table; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--table', default=str(ROOT / 'out' / 'reliability.md'),
                        help='the table a test run wrote (default out/reliability.md)')
    parser.add_argument('--doc', '--readme', dest='readme',
                        default=str(ROOT / 'doc' / 'reliability.md'),
                        help='the document holding the block (default doc/reliability.md)')
    args = parser.parse_args(argv)
    table_path, readme_path = Path(args.table), Path(args.readme)
    if not table_path.is_file():
        print(f'{table_path} not found: run the tests first', file=sys.stderr)
        return 2
    table = table_path.read_text()
    try:
        text = updated(readme_path.read_text(), table)
    except ValueError as exc:
        print(f'{exc}', file=sys.stderr)
        return 2
    readme_path.write_text(text)
    rows = len(table.strip().splitlines()) - 2
    print(f'{readme_path}: reliability table replaced ({rows} rows from {table_path})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
