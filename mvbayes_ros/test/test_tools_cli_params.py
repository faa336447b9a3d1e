# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The one --param syntax of the tools (tools/cli_params.py), and each tool reading it."""
import argparse

from mvbayes_ros.tools import (cli_params, part_fields_bandwidth, shelf_benchmark, speed_benchmark,
                               tracking_benchmark)
import pytest


def test_new_form_reads_yaml_values_like_ros():
    parse = cli_params.parse_param
    assert parse('eps:=0.2') == ('eps', 0.2)
    assert parse('num_samples:=60') == ('num_samples', 60)
    assert parse('refinement:=false') == ('refinement', False)
    assert parse('motion_model:=zero_velocity') == ('motion_model', 'zero_velocity')
    assert parse('world_bounds:=[0, 1]') == ('world_bounds', [0, 1])
    assert parse('label:="a b"') == ('label', 'a b')
    assert parse('path:=a=b') == ('path', 'a=b')        # only the first ':=' separates
    value = parse('tolerance:=1e-3')[1]                 # PyYAML alone would give a string
    assert isinstance(value, float) and value == pytest.approx(1e-3)


def test_old_form_is_accepted_with_a_deprecation_note():
    notes = []
    assert cli_params.parse_param('track_velocity=0.5', notes.append) == ('track_velocity', 0.5)
    assert cli_params.parse_param('motion_model="gaussian"', notes.append) == \
        ('motion_model', 'gaussian')
    assert cli_params.parse_param('weights=/tmp/x.pt', notes.append) == ('weights', '/tmp/x.pt')
    assert len(notes) == 3
    assert 'deprecated' in notes[0] and '--param track_velocity:=0.5' in notes[0]
    notes.clear()
    cli_params.parse_param('eps:=0.2', notes.append)
    assert notes == []                                  # the new form is silent


def test_bad_params_name_the_problem():
    with pytest.raises(ValueError, match='name:=value'):
        cli_params.parse_param('nonsense')
    with pytest.raises(ValueError, match='no name'):
        cli_params.parse_param(':=3')
    with pytest.raises(ValueError, match='bad value'):
        cli_params.parse_param('x:=[1, 2')


def test_later_params_win():
    assert cli_params.parse_params(['a:=1', 'b=2', 'a:=3'], warn=None) == {'a': 3, 'b': 2}


def test_one_parser_function_in_every_tool():
    # The tools must not keep parsers of their own: the same function everywhere.
    assert shelf_benchmark.parse_params is cli_params.parse_params
    assert speed_benchmark.parse_params is cli_params.parse_params
    assert tracking_benchmark.parse_params is cli_params.parse_params
    assert part_fields_bandwidth.parse_params is cli_params.parse_params


@pytest.mark.parametrize('main', [speed_benchmark.main, tracking_benchmark.main])
def test_synthetic_tools_reject_a_bad_param_with_usage_error(main, capsys):
    with pytest.raises(SystemExit) as stop:
        main(['--param', 'nonsense'])
    assert stop.value.code == 2
    assert 'name:=value' in capsys.readouterr().err


def test_shared_option_definition():
    parser = argparse.ArgumentParser()
    cli_params.add_param_argument(parser)
    args = parser.parse_args(['--param', 'a:=1', '--param', 'b:=x'])
    assert cli_params.parse_params(args.param) == {'a': 1, 'b': 'x'}


def test_no_tool_defines_its_own_param_option():
    from pathlib import Path
    package = Path(cli_params.__file__).resolve().parents[1]
    own = [str(path.relative_to(package)) for path in package.rglob('*.py')
           if path.name != 'cli_params.py'
           and "add_argument('--param'" in path.read_text().replace('"', "'")]
    assert own == []
