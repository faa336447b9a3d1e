# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Where the project's bundled data lives (the repository's top-level `data/` folder).

Looked up in order: $MVBAYES_DATA_DIR; `data/` of the source checkout this module lies in (also
a colcon `--symlink-install`); `./data` (an installed copy run from the repository root);
`share/mvbayes_ros/data` of an installed package.
"""
import os
from pathlib import Path


def data_root() -> Path:
    """Return the bundled data folder; ValueError naming the places tried when none exists."""
    tried = []
    if os.environ.get('MVBAYES_DATA_DIR'):
        tried.append(Path(os.environ['MVBAYES_DATA_DIR']))
    tried.append(Path(__file__).resolve().parents[3] / 'data')
    tried.append(Path.cwd() / 'data')  # an installed copy run from the repository root
    try:
        from ament_index_python.packages import get_package_share_directory
        tried.append(Path(get_package_share_directory('mvbayes_ros')) / 'data')
    except Exception:  # noqa: B902 - no ament index here: the other places remain
        pass
    for place in tried:
        if (place / 'shelf').is_dir():
            return place
    raise ValueError('bundled data not found (tried ' + ', '.join(map(str, tried))
                     + '); set MVBAYES_DATA_DIR to the data/ folder of the repository')


def shelf_root() -> Path:
    """Return the bundled Shelf folder."""
    return data_root() / 'shelf'
