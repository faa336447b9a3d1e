# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Regression guard: the per-frame cost of a fixed scene against the committed reference.

The cost is a ratio to a numpy workload timed in the same run (tools/cost_guard), so a
faster or slower machine does not move it; a change that makes a frame more than half again
as expensive does. A busy machine only inflates the ratio: a miss is measured once more,
with more rounds, before the test fails.
"""
import json
from pathlib import Path

from mvbayes_ros.tools import cost_guard

REFERENCE = Path(__file__).resolve().parent / 'data' / 'cost_reference.json'


def test_per_frame_cost_has_not_grown_by_half():
    reference = json.loads(REFERENCE.read_text())
    limit = cost_guard.ALLOWED_GROWTH * reference['ratio']
    result = cost_guard.measure(repeats=4)
    if result['ratio'] > limit:
        result = cost_guard.measure(repeats=8)
    assert result['ratio'] <= limit, (
        f'a frame of the fixed scene costs {result["scene_ms"]:.1f} ms, '
        f'{result["ratio"]:.2f} numpy workloads ({result["workload_ms"]:.1f} ms); the '
        f'reference is {reference["ratio"]:.2f} ({reference["scene_ms"]:.1f} ms / '
        f'{reference["workload_ms"]:.1f} ms): {result["ratio"] / reference["ratio"]:.2f}x, '
        f'more than {cost_guard.ALLOWED_GROWTH}x. Meant to cost more? Re-measure with '
        f'python -m mvbayes_ros.tools.cost_guard --write and say so in the commit.')
