# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Run ament_pep257 over the package."""
import logging
from pathlib import Path

from ament_pep257.main import main
import pytest

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parent.parent


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    """Check the docstrings of every Python file of the package and its tests."""
    monkeypatch.chdir(PACKAGE_SOURCE_DIR)
    # pydocstyle logs every file it checks at INFO, burying the errors in pytest's report.
    monkeypatch.setattr(logging.getLogger('pydocstyle'), 'disabled', True)
    # The ament convention, except D213: the project writes multi-line docstrings with the
    # summary on the first line (PEP 257 allows both placements; ament already ignores D212).
    rc = main(argv=['--add-ignore', 'D213', '--', '.'])
    assert rc == 0, 'Found code style errors / warnings'
