"""ament_flake8 over the package, its tests and setup.py (as an ament_python package does)."""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parent.parent
LINT = ('import sys\n'
        'from ament_flake8.main import main_with_errors\n'
        'rc, errors = main_with_errors(argv=sys.argv[1:])\n'
        'print(f"{len(errors)} code style errors / warnings")\n'
        'sys.exit(rc)\n')


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    # in a process of its own: flake8 forks its workers, and a fork of this process, which
    # the node tests leave with DDS threads, may deadlock on a lock one of them held
    paths = [str(ROOT / p) for p in ('baxter_constrained_ctrl', 'test', 'setup.py')]
    run = subprocess.run([sys.executable, '-c', LINT, *paths], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stdout[-20000:] + run.stderr[-2000:]
