"""tools/update_readme_reliability.py: doc/reliability.md's block from out/reliability.md."""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / 'tools' / 'update_readme_reliability.py'
HEADER = '| input or fault | tries | behaviour required | behaviour seen |\n|---|---|---|---|\n'


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)],
                          capture_output=True, text=True, timeout=60)


def test_the_block_is_replaced_and_nothing_else(tmp_path):
    readme = tmp_path / 'README.md'
    readme.write_text('# title\n\nbefore\n<!-- reliability:begin -->\n' + HEADER
                      + '| old row | 1 | a | b |\n<!-- reliability:end -->\n\nafter\n')
    table = tmp_path / 'reliability.md'
    table.write_text(HEADER + '| new row | 3 | c | d |\n| second | 1 | e | f |\n')
    result = run('--table', table, '--readme', readme)
    assert result.returncode == 0, result.stderr
    assert '2 rows' in result.stdout
    assert readme.read_text() == ('# title\n\nbefore\n<!-- reliability:begin -->\n' + HEADER
                                  + '| new row | 3 | c | d |\n| second | 1 | e | f |\n'
                                  '<!-- reliability:end -->\n\nafter\n')


def test_no_table_or_no_block_changes_nothing(tmp_path):
    readme = tmp_path / 'README.md'
    readme.write_text('no block here\n')
    result = run('--table', tmp_path / 'missing.md', '--readme', readme)
    assert result.returncode == 2 and 'run the tests first' in result.stderr
    table = tmp_path / 'reliability.md'
    table.write_text(HEADER + '| row | 1 | a | b |\n')
    result = run('--table', table, '--readme', readme)
    assert result.returncode == 2 and 'one reliability block, found 0' in result.stderr
    result = run('--table', table, '--doc', readme)
    assert result.returncode == 2 and 'one reliability block, found 0' in result.stderr
    assert readme.read_text() == 'no block here\n'
    table.write_text('not a table\n')
    readme.write_text('<!-- reliability:begin -->\nx\n<!-- reliability:end -->\n')
    result = run('--table', table, '--readme', readme)
    assert result.returncode == 2 and 'header line' in result.stderr


def test_the_repository_doc_has_the_block_and_the_readme_links_it():
    text = (ROOT / 'doc' / 'reliability.md').read_text()
    assert text.count('<!-- reliability:begin -->') == text.count('<!-- reliability:end -->') == 1
    assert text.split('<!-- reliability:begin -->\n')[1].startswith(HEADER)
    assert '.venv/bin/python tools/update_readme_reliability.py' in text
    readme = (ROOT / 'README.md').read_text()
    assert '](doc/reliability.md)' in readme
    assert 'reliability:begin' not in readme and 'BAXTER_UPDATE_README' not in readme
