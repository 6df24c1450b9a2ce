"""ament_pep257 over the package and its tests (as an ament_python package does)."""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(ROOT / 'baxter_constrained_ctrl'), str(ROOT / 'test')])
    assert rc == 0, 'Found code style errors / warnings'
