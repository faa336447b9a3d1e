# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Per-frame stage timing of the tracker node (parameter `stage_timing_file`, docs/speed.md).

One JSON line per tracked frame: `decode` (the group's messages turned into arrays, summed
over its cameras), `sync` (first arrival of the group to the start of tracking: waiting for
the other cameras and for the node), the tracker's own stages (`Tracker.last_stage_ms`),
`publish` (building and publishing the skeleton and marker messages) and `frame` (start of
tracking to published), in milliseconds, with the number of live tracks. A line is written
and flushed per frame, so that a node stopped by a signal keeps every frame it finished.
`shelf_benchmark --timing` reads these in node mode (tools.stage_timing).
"""
import json


class StageLog:
    """Appends one JSON line of stage milliseconds per frame to a file."""

    def __init__(self, path: str):
        """Open (truncate) `path`."""
        self._handle = open(path, 'w')

    def record(self, stamp: float, decode_s: float, sync_s: float, tracker_ms: dict,
               publish_s: float, frame_s: float, tracks: int):
        """Write one frame's line (seconds in, milliseconds out)."""
        stages = {'decode': 1000.0 * decode_s, 'sync': 1000.0 * sync_s}
        stages.update({k: float(v) for k, v in tracker_ms.items()})
        stages['publish'] = 1000.0 * publish_s
        self._handle.write(json.dumps({'stamp': stamp, 'frame_ms': 1000.0 * frame_s,
                                       'stages': stages, 'tracks': int(tracks)}) + '\n')
        self._handle.flush()

    def close(self):
        """Close the file."""
        self._handle.close()
