# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The node's per-frame stage log and its summary in shelf_benchmark --timing (node mode)."""
from mvbayes_ros.ros.stage_log import StageLog
from mvbayes_ros.tools.stage_timing import StageTimings
import pytest


def test_the_node_stage_log_reads_back_as_stage_timings(tmp_path):
    path = tmp_path / 'stages.jsonl'
    log = StageLog(str(path))
    for k in range(4):
        log.record(0.04 * k, decode_s=0.002, sync_s=0.001 * k,
                   tracker_ms={'observe': 0.5, 'refine': 10.0 + k}, publish_s=0.003,
                   frame_s=0.02, tracks=k)
    log.close()
    timings = StageTimings.from_node_log(path)
    summary = timings.summary()
    assert summary['frames'] == 4
    assert timings.stage_names() == ['decode', 'sync', 'observe', 'refine', 'publish']
    assert summary['stages']['decode']['median'] == pytest.approx(2.0)
    assert summary['stages']['publish']['mean'] == pytest.approx(3.0)
    assert summary['stages']['refine']['max'] == pytest.approx(13.0)
    assert summary['frame_ms']['median'] == pytest.approx(20.0)
    assert summary['counts']['tracks']['max'] == 3
    assert 'decode' in timings.table()


def test_the_timing_header_names_the_node_threads_not_the_benchmark_s():
    import torch
    from mvbayes_ros.tools.shelf_benchmark import tracker_threads
    torch_threads = torch.get_num_threads()
    node_threads = torch_threads + 1
    assert tracker_threads('node', {'num_threads': node_threads}) == node_threads
    assert tracker_threads('node', {'num_threads': 0}) == 'default'
    assert tracker_threads('node', {}) == 1
    assert tracker_threads('in-process', {'num_threads': node_threads}) == torch_threads
