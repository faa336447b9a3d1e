# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""What the tests that run a node as its own process share: environment, spinning, stopping."""
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parent.parent


def package_env() -> dict:
    """Return the environment for a child process importing mvbayes_ros from this checkout."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(PACKAGE_SOURCE_DIR)] + [p for p in [os.environ.get('PYTHONPATH')] if p]))


def quick_tracker_command(camera_names, calibration, sync_max_delay: float,
                          sync_camera_timeout: float, diagnostics_period: float,
                          extra=()) -> list:
    """Command line of a tracker node in part-field mode, small and with non-learned models.

    The non-learned models: the tests must not depend on trained weights.
    """
    return [sys.executable, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args',
            '-p', f"cameras:=[{', '.join(repr(n) for n in camera_names)}]",
            '-p', f'calibration_file:={calibration}', *extra,
            '-p', 'qos_reliability:=reliable', '-p', 'qos_depth:=20',
            '-p', f'sync_max_delay:={sync_max_delay}',
            '-p', f'sync_camera_timeout:={sync_camera_timeout}',
            '-p', 'tracker.num_samples:=100', '-p', 'tracker.refine_samples:=20',
            '-p', 'motion_model:=constant_velocity', '-p', 'pose_generator:=gaussian',
            '-p', 'num_threads:=1', '-p', f'diagnostics_period:={diagnostics_period}',
            '-p', 'warning_throttle_period:=0.1']


def stamp_of(message) -> float:
    """Header stamp in seconds."""
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


def spin_for(executor, seconds: float):
    """Spin an executor for a while (in small steps, so callbacks run promptly)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)


def wait_for_node(player, executor, process: subprocess.Popen, publishers, timeout: float):
    """Wait until the node subscribes to all `publishers` and publishes its skeletons."""
    deadline = time.monotonic() + timeout
    while not all(p.get_subscription_count() for p in publishers):
        assert process.poll() is None, 'node exited: ' + process.stdout.read()
        assert time.monotonic() < deadline, 'node subscriptions not discovered in time'
        spin_for(executor, 0.1)
    while player.count_publishers('/skeletons') == 0:
        assert time.monotonic() < deadline, 'node publisher not discovered in time'
        spin_for(executor, 0.1)
    spin_for(executor, 0.5)  # let the node's subscriptions match ours


def wait_for_results(executor, enough, timeout: float):
    """Spin until `enough()` or the timeout, then one more diagnostics period."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        spin_for(executor, 0.2)
        if enough():
            break
    spin_for(executor, 1.0)


def stop_node(process: subprocess.Popen, timeout: float = 15.0) -> str:
    """SIGINT a node process and return its output; fail the test if it does not exit."""
    process.send_signal(signal.SIGINT)
    try:
        output, _ = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        output, _ = process.communicate()
        pytest.fail(f'node did not exit within {timeout:.0f} s of SIGINT:\n' + output[-3000:])
    return output


def kill_if_running(process: subprocess.Popen, output: str) -> str:
    """Kill a node process that is still running (a test failed midway); return its output."""
    if process.poll() is None:
        process.kill()
        output, _ = process.communicate()
    return output
