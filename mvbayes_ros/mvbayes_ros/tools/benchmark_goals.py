# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The goals a benchmark run is held to with `--check` (exit status 3 when one is missed).

shelf_benchmark checks the mean over its runs of the figures below (per dataset; a folder in
the detection layout has none unless `--goal NAME=VALUE` gives them); tracking_benchmark
checks its own goal (mean MOTA, person ID switches; `tracking_benchmark.GOAL_*`). The
minima sit below this release's records, so that a run misses them only when the tracker
got worse: Shelf 300-450 A1 100.00 +- 0.00, A3 97.06 +- 0.12 (10 seeds, README); synthetic
Campus aAvg 95.5, 90.6, 91.6 on scene seeds 0, 1, 2 (docs/benchmarks/campus_synthetic.json).
"""
from typing import Dict, List, Sequence, Tuple

GOAL_MISSED = 3
"""Exit status of a benchmark whose run missed its goal (1: an error, 2: bad arguments)."""

GOALS: Dict[str, Dict[str, float]] = {
    'shelf': {'A1': 99.0, 'A3': 96.5},
    'campus_synthetic': {'aAvg': 90.0},
}
"""Minimum of each figure (an actor's PCP, aAvg, gAvg or mota) per dataset name."""


def parse_goals(pairs: Sequence[str]) -> Dict[str, float]:
    """Parse `--goal NAME=VALUE` options into minima."""
    goals = {}
    for pair in pairs:
        name, sep, value = pair.partition('=')
        try:
            goals[name.strip()] = float(value)
        except ValueError:
            sep = ''
        if not sep or not name.strip():
            raise ValueError(f'--goal expects NAME=NUMBER, got {pair!r}')
    return goals


def figures(summary: dict) -> Dict[str, float]:
    """Mean figures over the runs of a shelf_benchmark summary (`summary_dict`)."""
    out = {name: stat['mean'] for name, stat in summary.get('mean', {}).items()}
    if 'mean_mota' in summary:
        out['mota'] = summary['mean_mota']['mean']
    return out


def check(summary: dict, goals: Dict[str, float]) -> Tuple[bool, List[str]]:
    """Hold the summary's mean figures to `goals`; return (all met, one line per figure)."""
    measured = figures(summary)
    lines, met = [], True
    for name, minimum in goals.items():
        if name not in measured:
            raise ValueError(f'goal {name!r}: the run has no such figure '
                             f'(it has {", ".join(sorted(measured))})')
        ok = measured[name] >= minimum
        met &= ok
        lines.append(f'  {name} {measured[name]:.2f} >= {minimum:g}: {"met" if ok else "MISSED"}')
    return met, lines
