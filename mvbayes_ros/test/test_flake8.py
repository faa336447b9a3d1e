# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Run ament_flake8 over the package (configuration as on a ROS install, lines up to 99)."""
from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parent.parent


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    """Check every Python file of the package, its setup.py and its tests."""
    # ament_flake8 skips hidden and underscore directories relative to the working directory.
    monkeypatch.chdir(PACKAGE_SOURCE_DIR)
    rc, errors = main_with_errors(argv=['--linelength', '99', '.'])
    assert rc == 0, 'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)
