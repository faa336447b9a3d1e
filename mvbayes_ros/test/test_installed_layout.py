# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Check the installed layout that `ros2 run mvbayes_ros <executable>` relies on.

`ros2 run` finds a package through the ament index (a marker file in
share/ament_index/resource_index/packages), reads share/<package>/package.xml and runs
lib/<package>/<executable>. The tests check the colcon install of this repository
(install/mvbayes_ros), or, without one, the mvbayes_ros prefix found on AMENT_PREFIX_PATH.
"""
import ast
import os
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

PACKAGE = 'mvbayes_ros'
PACKAGE_SOURCE_DIR = Path(__file__).resolve().parent.parent
REPOSITORY_INSTALL_PREFIX = PACKAGE_SOURCE_DIR.parent / 'install' / PACKAGE
MARKER = Path('share', 'ament_index', 'resource_index', 'packages', PACKAGE)


def find_install_prefix():
    """Return the install prefix of mvbayes_ros, or None when the package is not installed."""
    if (PACKAGE_SOURCE_DIR.parent / 'install').is_dir():
        return REPOSITORY_INSTALL_PREFIX
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix and (Path(prefix) / MARKER).exists():
            return Path(prefix)
    return None


def declared_console_scripts():
    """Parse setup.py's console_scripts into {executable name: 'module:function'}."""
    tree = ast.parse((PACKAGE_SOURCE_DIR / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == 'entry_points':
            entry_points = ast.literal_eval(node.value)
            scripts = {}
            for line in entry_points['console_scripts']:
                name, target = (part.strip() for part in line.split('='))
                scripts[name] = target
            return scripts
    raise AssertionError('setup.py declares no entry_points')


CONSOLE_SCRIPTS = declared_console_scripts()


@pytest.fixture(scope='module')
def install_prefix():
    """Install prefix of the package; skips the module when nothing is installed."""
    prefix = find_install_prefix()
    if prefix is None:
        pytest.skip('mvbayes_ros is not installed: no install/ beside the package sources and '
                    'no mvbayes_ros on AMENT_PREFIX_PATH (run bash scripts/setup.sh first)')
    return prefix


def test_console_scripts_declared():
    """The executables the README and the ROS graph rely on are all declared."""
    expected = {'tracker', 'replay', 'record', 'shelf_benchmark', 'speed_benchmark',
                'evaluate_models', 'train_models', 'convert_dataset'}
    assert expected <= set(CONSOLE_SCRIPTS)
    for name, target in CONSOLE_SCRIPTS.items():
        module, _, function = target.partition(':')
        assert module.startswith(PACKAGE + '.') and function, (name, target)


def test_ament_index_marker(install_prefix):
    """The package is registered in the ament resource index."""
    assert (install_prefix / MARKER).is_file()


def test_package_xml_installed(install_prefix):
    """share/mvbayes_ros/package.xml is the package's manifest."""
    manifest = install_prefix / 'share' / PACKAGE / 'package.xml'
    assert manifest.is_file()
    root = ElementTree.parse(manifest).getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == PACKAGE
    assert root.find('export').findtext('build_type') == 'ament_python'


def test_config_files_installed(install_prefix):
    """Every parameter file of config/ is installed to share/mvbayes_ros/config."""
    for source in sorted((PACKAGE_SOURCE_DIR / 'config').glob('*.yaml')):
        assert (install_prefix / 'share' / PACKAGE / 'config' / source.name).is_file(), source


@pytest.mark.parametrize('executable', sorted(CONSOLE_SCRIPTS))
def test_executable_installed(install_prefix, executable):
    """Each console script is an executable under lib/mvbayes_ros with a working interpreter."""
    path = install_prefix / 'lib' / PACKAGE / executable
    assert path.is_file(), f'{path} missing: ros2 run {PACKAGE} {executable} would fail'
    assert os.access(path, os.X_OK), f'{path} is not executable'
    shebang = path.read_text().splitlines()[0]
    assert shebang.startswith('#!'), shebang
    interpreter = shebang[2:].split()[0]
    assert os.access(interpreter, os.X_OK), f'{path}: interpreter {interpreter} not found'


def test_ament_index_lookup(install_prefix):
    """ament_index_python resolves the package to this prefix once the workspace is sourced."""
    ament_prefixes = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                      if p]
    if install_prefix not in ament_prefixes:
        pytest.skip(f'{install_prefix} is not on AMENT_PREFIX_PATH: source scripts/env.sh')
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    assert Path(get_package_prefix(PACKAGE)) == install_prefix
    assert Path(get_package_share_directory(PACKAGE)) == install_prefix / 'share' / PACKAGE


def test_console_script_targets_resolve():
    """Each console script's module imports and defines its function (so the executable runs).

    Done in a fresh interpreter, since the nodes import rclpy and torch.
    """
    probe = (
        'import importlib, sys\n'
        'failures = []\n'
        'for target in sys.argv[1:]:\n'
        '    module, _, function = target.partition(":")\n'
        '    try:\n'
        '        if not callable(getattr(importlib.import_module(module), function)):\n'
        '            failures.append(f"{target}: not callable")\n'
        '    except Exception as error:\n'
        '        failures.append(f"{target}: {type(error).__name__}: {error}")\n'
        'print("\\n".join(failures))\n'
        'sys.exit(1 if failures else 0)\n'
    )
    result = subprocess.run(
        [sys.executable, '-c', probe, *sorted(set(CONSOLE_SCRIPTS.values()))],
        cwd=PACKAGE_SOURCE_DIR, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, 'unresolvable console scripts:\n' + result.stdout + \
        result.stderr[-2000:]
