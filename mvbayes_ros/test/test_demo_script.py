# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""scripts/demo.sh writes its picture and tracks outside the tracked tree and says where."""
import os
from pathlib import Path
import subprocess

import pytest

REPOSITORY = Path(__file__).resolve().parents[2]


def _tracked_state():
    listed = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=all'],
                            cwd=REPOSITORY, capture_output=True, text=True)
    if listed.returncode != 0:
        pytest.skip('not a git checkout')
    files = subprocess.run(['git', 'ls-files', '-z'], cwd=REPOSITORY, capture_output=True,
                           text=True).stdout.split('\0')
    stamps = {name: (REPOSITORY / name).stat().st_mtime_ns for name in files
              if name and (REPOSITORY / name).is_file()}
    return listed.stdout, stamps


def test_demo_writes_outside_the_tracked_tree(tmp_path):
    if not (REPOSITORY / 'install' / '.mvbayes_build.sha256').is_file():
        pytest.skip('scripts/setup.sh has not run in this checkout (it would build here)')
    before = _tracked_state()
    out = tmp_path / 'demo'
    env = dict(os.environ, MVBAYES_DEMO_OUT=str(out))
    # A tiny in-process run: this checks where the demo writes, not the tracker.
    result = subprocess.run(
        ['bash', str(REPOSITORY / 'scripts' / 'demo.sh'), '--in-process', '--last-frame', '303',
         '--param', 'num_samples:=60', '--param', 'refine_samples:=10',
         '--param', 'num_threads:=1'],
        cwd=REPOSITORY, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert (out / 'shelf_demo.png').stat().st_size > 10_000
    assert (out / 'shelf_tracks.jsonl').is_file()
    assert f'picture {out / "shelf_demo.png"}' in result.stdout
    assert _tracked_state() == before          # no tracked file rewritten, nothing new
