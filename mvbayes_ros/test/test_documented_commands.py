# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Every tool command in README.md and docs/ parses as written (nothing is run).

Commands are taken from shell code blocks and inline code spans that start with one of the
package's executables. Optional parts in square brackets are read as given; commands with
placeholders that stand for a choice (`<dataset>`, `{a,b}`) are skipped. For the Python tools
the command line goes through the tool's own argument parser (its `main`, stopped right after
parsing) and every --param through the shared parser with a known tracker parameter name; for
the ROS nodes every --params-file must exist and every -p name must be a declared parameter.
"""
import argparse
import importlib
from pathlib import Path
import re
import shlex

from mvbayes_ros.tools import cli_params
import pytest

REPOSITORY = Path(__file__).resolve().parents[2]
TOOLS = {
    'shelf_benchmark': 'mvbayes_ros.tools.shelf_benchmark',
    'speed_benchmark': 'mvbayes_ros.tools.speed_benchmark',
    'tracking_benchmark': 'mvbayes_ros.tools.tracking_benchmark',
    'studio_benchmark': 'mvbayes_ros.tools.studio_benchmark',
    'mechanism_budget': 'mvbayes_ros.tools.mechanism_budget',
    'evaluate_models': 'mvbayes_ros.tools.evaluate_models',
    'train_models': 'mvbayes_ros.models.train',
    'convert_dataset': 'mvbayes_ros.tools.convert_dataset',
    'part_fields_bandwidth': 'mvbayes_ros.tools.part_fields_bandwidth',
    'part_network_benchmark': 'mvbayes_ros.tools.part_network_benchmark',
    'replay': 'mvbayes_ros.ros.replay',
    'record': 'mvbayes_ros.ros.exporter',
}
NODES = ('tracker', 'part_fields')
_START = re.compile(r'^(?:install/mvbayes_ros/lib/mvbayes_ros/)?(' +
                    '|'.join(list(TOOLS) + list(NODES)) + r')(?:\s|$)')


def _documents():
    return [REPOSITORY / 'README.md'] + sorted((REPOSITORY / 'docs').rglob('*.md'))


def documented_commands():
    """(file:line, command) for every tool command of the documentation."""
    found = []
    for path in _documents():
        lines = path.read_text().splitlines()
        in_block, shell, pending, start = False, False, '', 0
        for number, line in enumerate(lines, start=1):
            if line.strip().startswith('```'):
                in_block = not in_block
                shell = in_block and line.strip()[3:] in ('', 'bash', 'sh', 'shell', 'console')
                continue
            candidates = []
            if in_block and not shell:
                continue
            if in_block:
                text = line.split(' #')[0].strip() if not line.lstrip().startswith('#') else ''
                if pending:
                    text = pending + ' ' + text
                if text.endswith('\\'):
                    pending, start = text[:-1].strip(), start or number
                    continue
                candidates.append((start or number, text))
                pending, start = '', 0
            else:
                candidates += [(number, span) for span in re.findall(r'`([^`]+)`', line)]
            for where, text in candidates:
                words = text.split()
                if len(words) == 1 or words[1:2] == ['=']:
                    continue                    # a tool's name in the text, or Python code
                if _START.match(text) and not re.search(r'[<{]|\.\.\.$', text):
                    found.append((f'{path.relative_to(REPOSITORY)}:{where}', text))
    return found


class _Parsed(Exception):
    def __init__(self, namespace):
        super().__init__('parsed')
        self.namespace = namespace


def _parse_only(module_name: str, argv, monkeypatch):
    """Run the tool's main until its parser has read argv; return the namespace."""
    module = importlib.import_module(module_name)
    original = argparse.ArgumentParser.parse_args

    def parse_and_stop(self, args=None, namespace=None):
        raise _Parsed(original(self, args, namespace))
    monkeypatch.setattr(argparse.ArgumentParser, 'parse_args', parse_and_stop)
    try:
        module.main(argv)
    except _Parsed as parsed:
        return parsed.namespace
    except SystemExit as stop:
        raise AssertionError(f'argument error (exit {stop.code})') from None
    raise AssertionError('the tool never parsed its arguments')


def _words(command: str):
    words = shlex.split(command.replace('[', ' ').replace(']', ' '))
    return words[0].rsplit('/', 1)[-1], words[1:]


def _check_node(name: str, argv):
    from mvbayes_ros.ros.parameters import all_parameter_specs
    from mvbayes_ros.ros.part_fields_node import PARAMETERS
    specs = all_parameter_specs() if name == 'tracker' else PARAMETERS
    declared = {spec.name for spec in specs}
    assert argv[:1] == ['--ros-args'] or argv == ['--help'], argv
    for option, value in zip(argv, argv[1:]):
        if option == '--params-file':
            assert (REPOSITORY / value).is_file(), f'no parameter file {value}'
        elif option == '-p':
            key = value.split(':=', 1)[0]
            assert ':=' in value and key in declared, f'-p {value}: not a parameter of {name}'


COMMANDS = documented_commands()


def test_the_documentation_has_commands():
    tools = {_words(command)[0] for _, command in COMMANDS}
    assert {'shelf_benchmark', 'tracking_benchmark', 'speed_benchmark', 'tracker'} <= tools


@pytest.mark.parametrize('where, command', COMMANDS, ids=[w for w, _ in COMMANDS])
def test_documented_command_parses(where, command, monkeypatch):
    name, argv = _words(command)
    if name in NODES:
        _check_node(name, argv)
        return
    if argv == ['--help']:
        return
    args = _parse_only(TOOLS[name], argv, monkeypatch)
    if getattr(args, 'param', None):
        from mvbayes_ros.core.build import default_parameters
        notes = []
        params = cli_params.parse_params(args.param, warn=notes.append)
        assert notes == [], f'{where}: deprecated --param form'
        unknown = set(params) - set(default_parameters())
        assert not unknown, f'{where}: unknown tracker parameters {sorted(unknown)}'


def test_shelf_benchmark_without_output_writes_under_out(tmp_path, monkeypatch):
    # `shelf_benchmark --in-process --runs 10` as the README writes it, made tiny.
    from mvbayes_ros.tools import shelf_benchmark
    monkeypatch.chdir(tmp_path)
    assert shelf_benchmark.main(['--in-process', '--last-frame', '302', '--param',
                                 'num_samples:=60', '--param', 'refine_samples:=10',
                                 '--param', 'num_threads:=1']) == 0
    assert (tmp_path / 'out' / 'shelf' / 'tracks.jsonl').is_file()
    assert shelf_benchmark.default_output('some/where/my_rig/') == \
        Path('out') / 'my_rig' / 'tracks.jsonl'
