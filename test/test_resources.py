"""resources.py: the files the command line names are found where the package is installed."""

import json

from baxter_constrained_ctrl import resources


def test_the_foxglove_layout_is_found_beside_the_urdf():
    path = resources.foxglove_layout_path()
    assert path == resources.share_directory() / 'doc' / 'foxglove_layout.json'
    assert path.is_file() and json.loads(path.read_text())
    assert resources.config_path('baxter').is_file() and resources.urdf_path().is_file()
