"""
The product speaks of what it is, not of how it was made: no development history in it.

Its history (who worked on what, in which order, for which ticket) belongs in git. This
test reads the README, doc/, the package, its tests, configs and tools, and fails on any
line that speaks of work sessions, numbered issues or items, or earlier batches of work.
"""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parent.parent
PLACES = ('README.md', 'doc', 'baxter_constrained_ctrl', 'test', 'config', 'tools')
SUFFIXES = {'.md', '.py', '.yaml', '.yml', '.sh', '.txt', '.json', '.cfg', '.toml', ''}
HISTORY = re.compile(
    r"(?<![\w'\"(.])sessions?(?![\w'\",=:)])"     # "this session", "Session 4"; not code's
    r'|\bissues? #?\d+|\bissues \d+ and \d+'     # "issue 14", "issues 4 and 5"
    r'|\bitems? #?\d+\b'                        # "item 3"
    r'|\bearlier batch\b',
    re.IGNORECASE)


def files():
    """Yield every text file of the places checked, this file excepted."""
    for place in PLACES:
        path = ROOT / place
        candidates = [path] if path.is_file() else sorted(path.rglob('*'))
        for candidate in candidates:
            if (candidate.is_file() and candidate.suffix in SUFFIXES
                    and '__pycache__' not in candidate.parts
                    and candidate.resolve() != Path(__file__).resolve()):
                yield candidate


def offending_lines():
    """Return ``path:line: text`` for every line that speaks of the development history."""
    found = []
    for path in files():
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        for number, line in enumerate(text.splitlines(), 1):
            if HISTORY.search(line):
                found.append(f'{path.relative_to(ROOT)}:{number}: {line.strip()}')
    return found


def test_the_pattern_finds_history_and_spares_pytest():
    for line in ('measured in this session', '## Session 5: live steps', 'as issue 13 hoped',
                 'the speed targets of issues 4 and 5', 'item 2 of the list',
                 'an earlier batch the same evening', 'before this session'):
        assert HISTORY.search(line), line
    for line in ("@pytest.fixture(scope='session')", 'def pytest_sessionfinish(session, s):',
                 'start_new_session=True', 'a known issue of Fast DDS', 'the items of a list',
                 'request.session.config'):
        assert not HISTORY.search(line), line


def test_no_development_history_in_the_product():
    found = offending_lines()
    assert not found, ('development history belongs in git, not in the product; say what '
                       'is, not when or for which ticket it was found:\n' + '\n'.join(found))
