# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Data files are found relative to the package or given by option, never at machine paths."""
from pathlib import Path
import subprocess

from mvbayes_ros.data import paths
from mvbayes_ros.models import train
from mvbayes_ros.tools import evaluate_models
import numpy as np
import pytest

REPOSITORY = Path(__file__).resolve().parents[2]


def _write_positions(path: Path) -> Path:
    from mvbayes_ros.models import mocap
    mocap.save_positions(str(path), {'S11/walk': np.zeros((30, 14, 3), np.float32)})
    return path


def test_bundled_shelf_is_found_relative_to_the_package():
    assert (paths.shelf_root() / 'calibration.json').is_file()
    assert paths.shelf_root().resolve() == (REPOSITORY / 'data' / 'shelf').resolve()


def test_mocap_file_from_option_environment_or_data_folder(tmp_path, monkeypatch):
    monkeypatch.delenv(paths.MOCAP_ENV, raising=False)
    monkeypatch.setenv('MVBAYES_DATA_DIR', str(tmp_path / 'data'))
    monkeypatch.chdir(tmp_path)
    given = _write_positions(tmp_path / 'given.npz')
    assert paths.mocap_file(str(given)) == given
    from_env = _write_positions(tmp_path / 'env.npz')
    monkeypatch.setenv(paths.MOCAP_ENV, str(from_env))
    assert paths.mocap_file() == from_env
    assert paths.mocap_file(str(given)) == given          # the option wins
    monkeypatch.delenv(paths.MOCAP_ENV)
    (tmp_path / 'data' / 'mocap').mkdir(parents=True)
    in_data = _write_positions(tmp_path / 'data' / 'mocap' / paths.MOCAP_FILE_NAME)
    assert paths.mocap_file() == in_data


def test_missing_mocap_says_what_and_where_to_get_it(tmp_path):
    missing = tmp_path / 'nowhere.npz'
    with pytest.raises(FileNotFoundError) as error:
        paths.mocap_file(str(missing))
    text = str(error.value)
    assert str(missing) in text and 'docs/data_formats.md' in text and 'Human3.6M' in text
    assert (REPOSITORY / 'docs' / 'data_formats.md').is_file()   # the place it points to


@pytest.mark.parametrize('main, argv', [
    (evaluate_models.main, []),
    (train.main, ['motion', '--steps', '1']),
])
def test_tools_stop_with_a_message_without_mocap(main, argv, tmp_path, monkeypatch, capsys):
    missing = tmp_path / 'nowhere.npz'
    assert main(argv + ['--data', str(missing)]) == 2
    err = capsys.readouterr().err
    assert 'motion-capture positions file not found' in err and str(missing) in err


def test_no_development_machine_paths_in_the_repository():
    # Code, docs, scripts, tests and configuration stand alone: no absolute paths of the
    # development machines and no references to the data folder beside their checkouts.
    forbidden = ['/' + 'work/', '../' + 'shared', 'shared/' + 'data']
    listed = subprocess.run(['git', 'ls-files', '-co', '--exclude-standard'], cwd=REPOSITORY,
                            capture_output=True, text=True)
    if listed.returncode != 0:
        pytest.skip('not a git checkout')
    offenders = []
    for name in listed.stdout.split():
        path = REPOSITORY / name
        if path.suffix not in {'.py', '.md', '.sh', '.yaml', '.xml', '.cfg', '.txt', '.json',
                               '.js'} or not path.is_file():
            continue
        text = path.read_text(errors='replace')
        offenders += [f'{name}: {word}' for word in forbidden if word in text]
    assert offenders == []


def test_documented_limb_order_is_the_readers():
    import re
    from mvbayes_ros.data.body25 import BODY25_LIMBS
    text = (REPOSITORY / 'docs' / 'data_formats.md').read_text()
    block = text[text.index('(1,8) (9,10)'):text.index(': an n_a x n_b matrix')]
    pairs = [(int(a), int(b)) for a, b in re.findall(r'\((\d+),(\d+)\)', block)]
    assert pairs == list(BODY25_LIMBS)
