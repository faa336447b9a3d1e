# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""tools/front_end_benchmark: the node layouts it starts are the ones it says (nothing runs).

The single layout is the tracker node in image mode; the pipeline layout a part_fields node
with the front end feeding the tracker node in its part_fields mode. Every -p the benchmark
passes must be a parameter the node declares (a misspelt one would stop the node at start),
and the chosen front end and input width must reach the node that runs the network.
"""
import argparse
from pathlib import Path

from mvbayes_ros.ros import part_fields_node
from mvbayes_ros.ros.parameters import all_parameter_specs
from mvbayes_ros.tools.front_end_benchmark import (busy_cpu_ms_per_frame, cpu_bound_hz,
                                                   node_commands, variant)
import pytest

CAMERAS = ['0', '1', '2']


def _parameters(command):
    values = {}
    for flag, item in zip(command, command[1:]):
        if flag == '-p':
            name, _, value = item.partition(':=')
            values[name] = value
    return values


def _module(command):
    return command[command.index('-m') + 1]


def test_single_layout_is_the_tracker_node_in_image_mode():
    commands = node_commands('movenet:192', Path('m.onnx'), CAMERAS, Path('c.json'), 1, False)
    assert list(commands) == ['tracker']
    tracker = _parameters(commands['tracker'])
    assert _module(commands['tracker']) == 'mvbayes_ros.ros.tracker_node'
    assert tracker['input_mode'] == 'images'
    assert tracker['part_network'] == 'movenet'
    assert tracker['part_network_input_width'] == '192'
    assert tracker['part_network_model_path'] == 'm.onnx'
    declared = {spec.name for spec in all_parameter_specs()}
    assert set(tracker) <= declared, set(tracker) - declared


def test_pipeline_layout_runs_the_front_end_in_a_part_fields_node():
    commands = node_commands('movenet:192', Path('m.onnx'), CAMERAS, Path('c.json'), 1, True)
    assert list(commands) == ['part_fields', 'tracker']
    producer = _parameters(commands['part_fields'])
    tracker = _parameters(commands['tracker'])
    assert _module(commands['part_fields']) == 'mvbayes_ros.ros.part_fields_node'
    assert producer['part_network'] == 'movenet' and producer['input_width'] == '192'
    assert producer['cameras'] == tracker['cameras'] == "['0', '1', '2']"
    assert 'input_mode' not in tracker and 'part_network' not in tracker  # part_fields mode
    declared = {spec.name for spec in part_fields_node.PARAMETERS}
    assert set(producer) <= declared, set(producer) - declared
    declared = {spec.name for spec in all_parameter_specs()}
    assert set(tracker) <= declared, set(tracker) - declared


def test_front_end_variants_are_checked():
    assert variant('movenet:160') == 'movenet:160'
    for bad in ('posenet', 'movenet:wide'):
        with pytest.raises(argparse.ArgumentTypeError):
            variant(bad)


def test_split_layout_shares_the_cameras_between_two_part_fields_nodes():
    names = ['0', '1', '2', '3', '4']
    commands = node_commands('movenet', Path('m.onnx'), names, Path('c.json'), 1, True, 2)
    assert list(commands) == ['part_fields', 'part_fields_2', 'tracker']
    first, second = (_parameters(commands[n]) for n in ('part_fields', 'part_fields_2'))
    assert first['cameras'] == "['0', '1', '2']" and second['cameras'] == "['3', '4']"
    tracker = _parameters(commands['tracker'])
    assert tracker['cameras'] == str(names)
    # It waits for both nodes' fields: a partial frame would be tracked sooner and cheaper.
    assert float(tracker['sync_max_delay']) >= 1.0
    # The second node runs under a name of its own (two of one name clash in the graph).
    assert '__node:=mvbayes_part_fields_2' in commands['part_fields_2']
    assert not any(item.startswith('__node') for item in commands['part_fields'])


def test_busy_cpu_takes_out_the_idle_share_and_the_bound_counts_the_cores():
    busy = busy_cpu_ms_per_frame({'a': 2.0, 'b': 1.0}, {'a': 0.05, 'b': 0.0}, wall_s=10.0,
                                 frames=10)
    assert busy == pytest.approx({'a': 150.0, 'b': 100.0})
    assert cpu_bound_hz([150.0, 100.0], cores=2) == pytest.approx(1e3 / 150.0)
    # Three processes on two cores: the sum bounds before the busiest does.
    assert cpu_bound_hz([90.0, 90.0, 60.0], cores=2) == pytest.approx(2e3 / 240.0)
    assert cpu_bound_hz([90.0, 90.0, 60.0], cores=4) == pytest.approx(1e3 / 90.0)
