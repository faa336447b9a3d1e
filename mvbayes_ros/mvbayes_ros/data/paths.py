# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Where the project's data lives: the bundled `data/` folder and the user's motion capture.

The bundled folder (the repository's top-level `data/`) is looked up in order:
$MVBAYES_DATA_DIR; `data/` of the source checkout this module lies in (also a colcon
`--symlink-install`); `./data` (an installed copy run from the repository root);
`share/mvbayes_ros/data` of an installed package.

The motion capture for training and evaluating the learned models (Human3.6M positions, not
shipped: research-use licence, 40 MB) is found by `mocap_file`: a path given by option, else
$MVBAYES_MOCAP_FILE, else `mocap/h36m_positions_25fps.npz` in one of the data folders above
(e.g. a copy or link at `data/mocap/` of the checkout, which git ignores). Its format:
docs/data_formats.md.
"""
import os
from pathlib import Path
from typing import List, Optional

MOCAP_ENV = 'MVBAYES_MOCAP_FILE'
MOCAP_FILE_NAME = 'h36m_positions_25fps.npz'
DATA_FORMATS_DOC = 'docs/data_formats.md'


def _candidate_roots() -> List[Path]:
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
    return tried


def data_root() -> Path:
    """Return the bundled data folder; ValueError naming the places tried when none exists."""
    tried = _candidate_roots()
    for place in tried:
        if (place / 'shelf').is_dir():
            return place
    raise ValueError('bundled data not found (tried ' + ', '.join(map(str, tried))
                     + '); set MVBAYES_DATA_DIR to the data/ folder of the repository')


def shelf_root() -> Path:
    """Return the bundled Shelf folder."""
    return data_root() / 'shelf'


def mocap_candidates(explicit: Optional[str] = None) -> List[Path]:
    """Return the places `mocap_file` looks at, in order."""
    if explicit:
        return [Path(explicit).expanduser()]
    places = []
    if os.environ.get(MOCAP_ENV):
        places.append(Path(os.environ[MOCAP_ENV]).expanduser())
    places += [root / 'mocap' / MOCAP_FILE_NAME for root in _candidate_roots()]
    return places


def find_mocap_file(explicit: Optional[str] = None) -> Optional[Path]:
    """Return the motion-capture positions file, or None when it is nowhere to be found."""
    for place in mocap_candidates(explicit):
        if place.is_file():
            return place
    return None


def mocap_file(explicit: Optional[str] = None) -> Path:
    """Return the motion-capture positions file; FileNotFoundError saying how to get one."""
    found = find_mocap_file(explicit)
    if found is not None:
        return found
    tried = ', '.join(map(str, mocap_candidates(explicit)))
    raise FileNotFoundError(
        f'motion-capture positions file not found (tried {tried}). It is not shipped: '
        f'Human3.6M is released for research use only (http://vision.imar.ro/human3.6m). '
        f'Convert its 3D joint positions (or AMASS, CMU, your own capture) to the positions '
        f'format of {DATA_FORMATS_DOC}, then pass --data FILE, set {MOCAP_ENV}=FILE, or put '
        f'it at data/mocap/{MOCAP_FILE_NAME} of the checkout.')
