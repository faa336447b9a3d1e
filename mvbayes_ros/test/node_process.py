"""What the tests that run a node as its own process share: environment, spinning, stopping."""
import os
from pathlib import Path
import signal
import subprocess
import time

import pytest

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parent.parent


def package_env() -> dict:
    """Return the environment for a child process importing mvbayes_ros from this checkout."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(PACKAGE_SOURCE_DIR)] + [p for p in [os.environ.get('PYTHONPATH')] if p]))


def spin_for(executor, seconds: float):
    """Spin an executor for a while (in small steps, so callbacks run promptly)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)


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
