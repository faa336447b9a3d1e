# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Launch files, the RViz view and the package manifests, checked without running them.

launch / launch_ros are not on PyPI, so the launch files are parsed (ast) rather than run: they
must compile, use only the launch arguments they declare, pass only parameters the tracker
declares, name only existing parameter files and executables, and give replay / record only
options their parsers know.
"""
import ast
from pathlib import Path
import re
import xml.etree.ElementTree as ElementTree

from mvbayes_ros.ros import exporter, replay
from mvbayes_ros.ros import parameters as params
from mvbayes_ros.ros.tracker_node import MARKERS_TOPIC
import pytest
import yaml

PACKAGE = Path(__file__).resolve().parent.parent
REPOSITORY = PACKAGE.parent
LAUNCH = PACKAGE / 'launch'
LAUNCH_FILES = sorted(LAUNCH.glob('*.launch.py'))
ROS_PARAMETERS = {'use_sim_time'}


def tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), filename=str(path))


def calls(module: ast.Module, name: str):
    """Every call of a function or class named name (plain or attribute)."""
    for node in ast.walk(module):
        if isinstance(node, ast.Call):
            func = node.func
            called = func.id if isinstance(func, ast.Name) else getattr(func, 'attr', None)
            if called == name:
                yield node


def declared_arguments(module: ast.Module, tracker: ast.Module):
    """Names in the ARGUMENTS table (replay's extends tracker.launch.py's)."""
    names = set()
    for source in (module, tracker):
        for node in ast.walk(source):
            if isinstance(node, ast.Assign) and getattr(node.targets[0], 'id', '') == 'ARGUMENTS':
                value = node.value.right if isinstance(node.value, ast.BinOp) else node.value
                names |= {entry[0] for entry in ast.literal_eval(value)}
    return names


def first_string(call: ast.Call):
    if call.args and isinstance(call.args[0], ast.Constant):
        return call.args[0].value
    return None


def test_there_are_a_tracker_and_a_replay_launch():
    assert {p.name for p in LAUNCH_FILES} == {'tracker.launch.py', 'replay.launch.py'}


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_file_compiles_and_defines_generate_launch_description(path):
    module = tree(path)
    compile(module, str(path), 'exec')
    functions = {n.name for n in module.body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in functions
    assert ast.get_docstring(module)


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_only_declared_launch_arguments_are_read(path):
    module = tree(path)
    declared = declared_arguments(module, tree(LAUNCH / 'tracker.launch.py'))
    assert {'dataset', 'config', 'namespace', 'use_sim_time'} <= declared
    used = {first_string(c) for name in ('LaunchConfiguration', 'value')
            for c in calls(module, name)} - {None}
    assert used, 'no launch argument read'
    assert used <= declared, sorted(used - declared)


def test_every_parameter_the_tracker_launch_passes_is_declared():
    module = tree(LAUNCH / 'tracker.launch.py')
    declared = {spec.name for spec in params.all_parameter_specs()} | ROS_PARAMETERS
    keys = set()
    for node in ast.walk(module):
        if isinstance(node, ast.Dict) and node.keys and all(
                isinstance(k, ast.Constant) and isinstance(k.value, str) for k in node.keys):
            keys |= {k.value for k in node.keys}
    assert {'use_sim_time', 'world_frame'} <= keys
    assert keys <= declared, sorted(keys - declared)
    # The dataset default names a shipped parameter file.
    arguments = {entry[0]: entry[1] for entry in ast.literal_eval(next(
        n.value for n in module.body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], 'id', '') == 'ARGUMENTS'))}
    assert (PACKAGE / 'config' / f"{arguments['dataset']}.yaml").is_file()


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_named_config_files_and_executables_exist(path):
    text = path.read_text()
    for name in re.findall(r'config/([\w.]+\.(?:yaml|xml))', text):
        assert (PACKAGE / 'config' / name).is_file(), name
    scripts = set(re.findall(r"'(\w+) = mvbayes_ros\.", (PACKAGE / 'setup.py').read_text()))
    for call in calls(tree(path), 'Node'):
        keywords = {k.arg: k.value for k in call.keywords}
        assert ast.literal_eval(keywords['package']) == 'mvbayes_ros'
        assert ast.literal_eval(keywords['executable']) in scripts


def _options(parser):
    return {option for action in parser._actions for option in action.option_strings}


def test_replay_and_record_get_only_their_own_options():
    module = tree(LAUNCH / 'replay.launch.py')
    lists = {}
    for node in ast.walk(module):
        if isinstance(node, (ast.Assign, ast.AugAssign)):
            target = node.targets[0] if isinstance(node, ast.Assign) else node.target
            name = getattr(target, 'id', '')
            if name in ('replay_arguments', 'record_arguments'):
                lists.setdefault(name, set()).update(
                    n.value for n in ast.walk(node.value)
                    if isinstance(n, ast.Constant) and str(n.value).startswith('--'))
    assert lists['replay_arguments'] and lists['record_arguments']
    assert lists['replay_arguments'] <= _options(replay.build_parser())
    assert lists['record_arguments'] <= _options(exporter.build_parser())


def test_lock_step_parameters_are_declared():
    document = yaml.safe_load((PACKAGE / 'config' / 'lock_step.yaml').read_text())
    declared = {spec.name for spec in params.all_parameter_specs()}
    assert set(document['/**']['ros__parameters']) <= declared


def test_rviz_view_shows_markers_and_camera_frames():
    view = yaml.safe_load((PACKAGE / 'rviz' / 'tracker.rviz').read_text())
    manager = view['Visualization Manager']
    displays = {d['Class']: d for d in manager['Displays']}
    assert displays['rviz_default_plugins/MarkerArray']['Topic']['Value'] == '/' + MARKERS_TOPIC
    assert 'rviz_default_plugins/TF' in displays
    world = next(s.default for s in params.all_parameter_specs() if s.name == 'world_frame')
    assert manager['Global Options']['Fixed Frame'] == world


def test_launch_rviz_and_license_are_installed():
    share = REPOSITORY / 'install' / 'mvbayes_ros' / 'share' / 'mvbayes_ros'
    if not share.is_dir():
        pytest.skip('no colcon install/ (bash scripts/setup.sh)')
    for path in LAUNCH_FILES + [PACKAGE / 'rviz' / 'tracker.rviz', PACKAGE / 'LICENSE']:
        assert (share / path.relative_to(PACKAGE)).is_file(), path
    assert (REPOSITORY / 'install' / 'mvbayes_msgs' / 'share' / 'mvbayes_msgs'
            / 'LICENSE').is_file()


# -- manifests and XML (what ament_xmllint checks; it is not on PyPI) ------------------------

MANIFESTS = [PACKAGE / 'package.xml', REPOSITORY / 'mvbayes_msgs' / 'package.xml']


@pytest.mark.parametrize('path', MANIFESTS, ids=lambda p: p.parent.name)
def test_package_xml_is_valid_format_3_with_a_matching_license(path):
    catkin_pkg = pytest.importorskip('catkin_pkg.package')
    package = catkin_pkg.parse_package(str(path))  # validates against the format's rules
    assert package.package_format == 3
    assert [str(lic) for lic in package.licenses] == ['MIT']
    license_file = path.parent / 'LICENSE'
    assert license_file.read_text().startswith('MIT License')
    assert license_file.read_text() == (REPOSITORY / 'LICENSE').read_text()


def test_runtime_imports_are_declared_dependencies():
    package = ElementTree.parse(PACKAGE / 'package.xml').getroot()
    depends = {e.text for e in package if e.tag in ('exec_depend', 'depend')}
    # Import name -> rosdep key, for every third-party or ROS package the code imports.
    keys = {'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces', 'numpy': 'python3-numpy',
            'scipy': 'python3-scipy', 'yaml': 'python3-yaml', 'cv2': 'python3-opencv',
            'tqdm': 'python3-tqdm', 'torch': 'python3-torch', 'rosbags': 'python3-rosbags-pip',
            'onnxruntime': 'python3-onnxruntime-pip', 'tf2_msgs': 'tf2_msgs',
            'matplotlib': 'python3-matplotlib', 'ament_index_python': 'ament_index_python'}
    for name in ('std_msgs', 'geometry_msgs', 'sensor_msgs', 'visualization_msgs',
                 'diagnostic_msgs', 'builtin_interfaces', 'mvbayes_msgs'):
        keys[name] = name
    imported = set()
    for path in (PACKAGE / 'mvbayes_ros').rglob('*.py'):
        for node in ast.walk(tree(path)):
            if isinstance(node, ast.Import):
                imported |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                imported.add(node.module.split('.')[0])
    for name in imported & set(keys):
        assert keys[name] in depends, f'{name} is imported but {keys[name]} is not declared'
    assert {'tf2_msgs', 'cv2', 'tqdm', 'rosbags', 'onnxruntime'} <= imported


@pytest.mark.parametrize('path', sorted(PACKAGE.glob('config/*.xml')) + MANIFESTS,
                         ids=lambda p: p.name)
def test_xml_files_are_well_formed(path):
    ElementTree.parse(path)


@pytest.mark.parametrize('dataset', ['shelf', 'campus'])
def test_tracker_launch_starts_the_node_where_launch_is_installed(dataset):
    """With an apt ROS (launch and launch_ros installed), run the launch file for real."""
    pytest.importorskip('launch_ros.actions', reason='launch_ros is not installed (PyPI)')
    import threading
    import time
    import launch
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    exits = []
    began = time.monotonic()
    service = launch.LaunchService(argv=[])
    service.include_launch_description(launch.LaunchDescription([
        launch.actions.RegisterEventHandler(launch.event_handlers.OnProcessExit(
            on_exit=lambda event, context: exits.append(
                (event.returncode, time.monotonic() - began)))),
        launch.actions.IncludeLaunchDescription(
            PythonLaunchDescriptionSource(str(LAUNCH / 'tracker.launch.py')),
            launch_arguments=[('namespace', 'launch_test'), ('dataset', dataset)])]))
    timer = threading.Timer(20.0, service.shutdown)
    timer.start()
    try:
        service.run()
    finally:
        timer.cancel()
    # The node ran until the launch service stopped it, then exited cleanly.
    assert len(exits) == 1 and exits[0][0] == 0 and exits[0][1] > 19.0, exits
