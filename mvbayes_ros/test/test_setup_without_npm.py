# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Setup and image mode on a machine without npm (no registry access needed)."""
import hashlib
import os
from pathlib import Path
import subprocess
import sys

from mvbayes_ros.vision import model_store
import pytest

REPOSITORY = Path(__file__).resolve().parents[2]
NPM_TOOLS = {'npm', 'npx', 'node', 'nodejs', 'corepack'}


def _path_without_npm(tmp_path: Path) -> str:
    """Return a PATH of one folder linking every command of PATH except npm and node."""
    bin_dir = tmp_path / 'bin'
    bin_dir.mkdir()
    for folder in os.environ.get('PATH', '').split(os.pathsep):
        if not folder or not os.path.isdir(folder):
            continue
        for entry in os.listdir(folder):
            source = os.path.join(folder, entry)
            if entry in NPM_TOOLS or (bin_dir / entry).exists() or not os.access(source, os.X_OK):
                continue
            (bin_dir / entry).symlink_to(source)
    return str(bin_dir)


def _env(tmp_path: Path, path: str) -> dict:
    env = dict(os.environ, PATH=path, MVBAYES_MODEL_DIR=str(tmp_path / 'models'))
    env.pop('MVBAYES_FORCE_SETUP', None)      # the stamps' fast path: no pip, no colcon here
    env['PYTHONPATH'] = os.pathsep.join(
        p for p in [str(REPOSITORY / 'mvbayes_ros'), env.get('PYTHONPATH', '')] if p)
    return env


def test_model_store_setup_without_npm_prints_one_line_and_succeeds(tmp_path):
    env = _env(tmp_path, str(tmp_path))          # nothing on PATH at all
    command = [sys.executable, '-m', 'mvbayes_ros.vision.model_store']
    result = subprocess.run(command + ['--setup'], env=env, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1
    assert 'image mode' in lines[0] and 'unavailable' in lines[0]
    assert '`bash scripts/setup.sh`' in lines[0] and '--archive' in lines[0]
    # Asked for the model itself (not setup), the missing npm is an error.
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 1 and 'npm is needed' in result.stderr


def test_setup_script_succeeds_without_npm(tmp_path):
    if not (REPOSITORY / 'install' / '.mvbayes_build.sha256').is_file():
        pytest.skip('scripts/setup.sh has not run in this checkout (it would build here)')
    env = _env(tmp_path, _path_without_npm(tmp_path))
    result = subprocess.run(['bash', str(REPOSITORY / 'scripts' / 'setup.sh')], env=env,
                            capture_output=True, text=True, timeout=600, cwd=REPOSITORY)
    assert result.returncode == 0, result.stdout + result.stderr
    unavailable = [line for line in result.stdout.splitlines() if 'unavailable' in line]
    assert len(unavailable) == 1 and unavailable[0].startswith('[setup] image mode')
    assert '[setup] done' in result.stdout


def test_image_mode_start_error_says_how_to_add_the_network(tmp_path, monkeypatch):
    from mvbayes_ros.ros.node_common import load_part_network, StartupError
    monkeypatch.setenv('MVBAYES_MODEL_DIR', str(tmp_path / 'models'))
    for path in ('', str(tmp_path / 'models' / model_store.MODEL_NAME)):
        with pytest.raises(StartupError) as error:
            load_part_network(path, 'cpu', 1, "input_mode 'images'")
        text = str(error.value)
        assert 'image mode (input_mode: images) is unavailable' in text
        assert '`bash scripts/setup.sh`' in text
    # Once the network is there, the hint goes away.
    (tmp_path / 'models').mkdir()
    (tmp_path / 'models' / model_store.MODEL_NAME).write_bytes(b'x')
    assert model_store.missing_model_hint() == ''


def test_the_table_of_pinned_archives_takes_another_model(tmp_path, monkeypatch):
    archive = tmp_path / 'other-1.0.0.tgz'
    archive.write_bytes(b'an archive')
    converted = []

    def convert(pinned, source, output):
        converted.append(source)
        output.write_bytes(b'model of ' + source.read_bytes())

    other = model_store.PinnedArchive(
        name='other', package='@someone/other', version='1.0.0',
        sha256=hashlib.sha256(b'an archive').hexdigest(), model_file='other.onnx',
        convert=convert, converter_version='1')
    monkeypatch.setitem(model_store.PINNED_MODELS, 'other', other)
    assert other.archive_file == 'someone-other-1.0.0.tgz'
    path = model_store.ensure_model('other', tmp_path / 'models', archive=archive)
    assert path.read_bytes() == b'model of an archive'
    assert model_store.ensure_model('other', tmp_path / 'models', archive=archive) == path
    assert len(converted) == 1                          # stamped: not converted again
    wrong = tmp_path / 'wrong.tgz'
    wrong.write_bytes(b'tampered')
    with pytest.raises(model_store.ModelUnavailable, match='SHA-256'):
        model_store.ensure_model('other', tmp_path / 'again', archive=wrong)
    monkeypatch.setenv('PATH', str(tmp_path))          # no npm: a FetchToolMissing
    with pytest.raises(model_store.FetchToolMissing, match='npm pack @someone/other@1.0.0'):
        model_store.ensure_model('other', tmp_path / 'fresh')
