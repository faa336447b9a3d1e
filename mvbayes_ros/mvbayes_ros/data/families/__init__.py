# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Synthetic scene families: one module per family, found by name.

Every module in this package is one family of studio scenes that stresses one thing real rigs
do (crowds, the edge of coverage, miscalibrated cameras, people entering half hidden, ...).
A family module defines:

- ``NAME`` (str, the module's name) and ``DESCRIPTION`` (one line);
- ``TUNE_SEEDS`` (seeds a developer may look at while changing the tracker) and
  ``CHECK_SEEDS`` (seeds that are only ever checked, never tuned on; disjoint from
  ``TUNE_SEEDS``), so that every family keeps scenes nothing was fitted to;
- ``DEFAULT_FRAMES`` (int);
- ``make_scene(seed, detection_model='shelf_measured', num_frames=DEFAULT_FRAMES)`` returning a
  ``data.synthetic.SyntheticScene``;
- optionally ``extra_metrics(scene, truth, predictions) -> dict`` for what the family is about
  (e.g. the share of frames with the hips within 10 cm at the edge of coverage).

Adding a family is adding a module: nothing here lists them by hand.
"""
import importlib
import pkgutil
from types import ModuleType
from typing import List

REQUIRED = ('NAME', 'DESCRIPTION', 'TUNE_SEEDS', 'CHECK_SEEDS', 'DEFAULT_FRAMES', 'make_scene')


def family_names() -> List[str]:
    """Return the names of every family module in this package, sorted."""
    return sorted(info.name for info in pkgutil.iter_modules(__path__)
                  if not info.name.startswith('_'))


def load_family(name: str) -> ModuleType:
    """Import one family by name and check that it defines the family interface."""
    if name not in family_names():
        raise ValueError(f'unknown scene family {name!r}; known: {", ".join(family_names())}')
    module = importlib.import_module(f'{__name__}.{name}')
    missing = [attr for attr in REQUIRED if not hasattr(module, attr)]
    if missing:
        raise TypeError(f'scene family {name!r} lacks {", ".join(missing)}')
    if set(module.TUNE_SEEDS) & set(module.CHECK_SEEDS):
        raise ValueError(f'scene family {name!r}: TUNE_SEEDS and CHECK_SEEDS overlap')
    return module
