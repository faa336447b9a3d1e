# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The shipped parameter files: every key is a declared parameter and every value is valid."""
from pathlib import Path

from mvbayes_ros.ros import parameters as params
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file

CONFIG_DIR = Path(__file__).resolve().parent.parent / 'config'
NODE = 'mvbayes_tracker'


def load(name):
    """Name -> rclpy Parameter of one YAML file (its '/**' section: any node name)."""
    messages = parameter_dict_from_yaml_file(str(CONFIG_DIR / name), use_wildcard=True)
    return {name: Parameter.from_parameter_msg(msg) for name, msg in messages.items()}


@pytest.mark.parametrize('name', ['default.yaml', 'shelf.yaml', 'campus.yaml', 'lock_step.yaml'])
def test_config_applies_to_any_node_name_and_namespace(name):
    # A file keyed by the node name breaks `-r __node:=...` and `-r __ns:=...`.
    import yaml
    assert list(yaml.safe_load((CONFIG_DIR / name).read_text())) == ['/**']


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def test_default_yaml_lists_every_default():
    values = {name: p.value for name, p in load('default.yaml').items()}
    for spec in params.all_parameter_specs():
        if spec.default is None or spec.required:
            assert spec.name not in values, spec.name
            continue
        value = values.pop(spec.name)
        if isinstance(spec.default, list):
            value = list(value)
        assert value == spec.default, spec.name
    assert values == {}, f'unknown parameters in default.yaml: {sorted(values)}'


@pytest.mark.parametrize('name', ['shelf.yaml', 'campus.yaml'])
def test_dataset_config_is_valid(context, name):
    overrides = {**load('default.yaml'), **load(name)}
    known = {s.name for s in params.all_parameter_specs()}
    assert set(overrides) <= known, sorted(set(overrides) - known)
    node = Node(NODE, context=context, parameter_overrides=list(overrides.values()))
    try:
        values = params.declare_parameters(node)
    finally:
        node.destroy_node()
    assert params.camera_namespaces(values) == [f'cam{c}' for c in values['cameras']]
    assert (CONFIG_DIR.parent.parent / values['calibration_file']).exists()
