# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The one `--param name:=value` syntax of the command-line tools.

Every tool that overrides tracker parameters (shelf_benchmark, tracking_benchmark,
speed_benchmark) reads them with `parse_params`, in the syntax of ROS 2's
``--ros-args -p name:=value``: the value is YAML (``0.5``, ``1e-3``, ``true``, ``gru``,
``[1, 2]``, ``"a string"``). Earlier releases of tracking_benchmark and speed_benchmark took
``name=value`` with a JSON value; that form is still accepted, read as before, with a
deprecation note on stderr.
"""
import json
import sys
from typing import Callable, Dict, Iterable, Optional, Tuple

NEW_SEPARATOR = ':='
OLD_SEPARATOR = '='
METAVAR = 'NAME:=VALUE'
HELP = 'tracker parameter override, NAME:=VALUE with a YAML value (repeatable)'


def _warn_to_stderr(message: str) -> None:
    print(message, file=sys.stderr)


def _yaml_value(text: str, original: str):
    import yaml
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f'--param {original!r}: bad value: {err}') from err
    if isinstance(value, str):
        # PyYAML (YAML 1.1) reads 1e-3 as a string; ROS's parameter parser reads it as a
        # double. Follow ROS.
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _json_value(text: str):
    # The deprecated form's reading, unchanged: JSON, else the plain string (e.g. a path).
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_param(text: str, warn: Optional[Callable[[str], None]] = _warn_to_stderr
                ) -> Tuple[str, object]:
    """Parse one ``name:=value`` (or deprecated ``name=value``) into (name, value).

    ValueError with a readable message when there is no separator, no name or a bad value.
    `warn` receives the deprecation note of the old form (None: silent).
    """
    if NEW_SEPARATOR in text:
        name, value = text.split(NEW_SEPARATOR, 1)
        parsed = None
    elif OLD_SEPARATOR in text:
        name, value = text.split(OLD_SEPARATOR, 1)
        parsed = _json_value(value)
        if warn is not None and name.strip():
            warn(f'note: --param {text!r}: the name=value form is deprecated, write '
                 f'--param {name.strip()}:={value}')
    else:
        raise ValueError(f'--param expects name:=value, got {text!r}')
    name = name.strip()
    if not name:
        raise ValueError(f'--param {text!r} has no name')
    if parsed is None:
        parsed = _yaml_value(value, text)
    return name, parsed


def parse_params(texts: Iterable[str],
                 warn: Optional[Callable[[str], None]] = _warn_to_stderr) -> Dict[str, object]:
    """Parse every --param of a command line into {name: value} (a later one wins)."""
    return dict(parse_param(text, warn) for text in texts)


def add_param_argument(parser, help_text: str = HELP) -> None:
    """Add the shared repeatable ``--param NAME:=VALUE`` option to an argparse parser."""
    parser.add_argument('--param', action='append', default=[], metavar=METAVAR, help=help_text)
