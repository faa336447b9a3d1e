# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Test setup shared by every test of mvbayes_ros.

Makes the package importable from its source tree (so the tests run both from a checkout and
against an installed copy) and isolates ROS communication: each test session gets its own ROS
domain and discovery stays on this host, so test runs of several people on one machine, or a
test run beside a live robot, never see each other's topics.
"""
import os
from pathlib import Path
import random
import sys

import pytest

TEST_DIR = Path(__file__).resolve().parent
PACKAGE_SOURCE_DIR = TEST_DIR.parent

for path in (str(PACKAGE_SOURCE_DIR), str(TEST_DIR)):
    if path not in sys.path:
        sys.path.insert(0, path)

# Set before any test creates an rclpy context; subprocesses inherit it. Domain ids up to 101
# keep Fast DDS's port arithmetic well inside the valid range (0..232). MVBAYES_TEST_DOMAIN_ID
# pins it, e.g. to debug with a second shell.
os.environ['ROS_DOMAIN_ID'] = os.environ.get(
    'MVBAYES_TEST_DOMAIN_ID', str(random.SystemRandom().randint(1, 101)))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# Jazzy deprecates ROS_LOCALHOST_ONLY in favour of the range above and warns when it is set.
os.environ.pop('ROS_LOCALHOST_ONLY', None)
os.environ.pop('ROS_STATIC_PEERS', None)


def pytest_configure(config):
    """Register the ament linter marks (on a ROS install ament_lint's plugin does it too)."""
    for mark in ('linter', 'flake8', 'pep257'):
        config.addinivalue_line('markers', f'{mark}: ament code style check')


@pytest.fixture(autouse=True)
def single_torch_thread():
    """Run torch single-threaded in tests: small ops on a shared CPU are faster that way."""
    import torch
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
