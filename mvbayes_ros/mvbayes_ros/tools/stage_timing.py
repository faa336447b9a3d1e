# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Per-stage timing of a tracker run: `shelf_benchmark --timing FILE` (docs/speed.md).

In process, after every `Tracker.step` the recorder takes the tracker's `last_stage_ms` (field
checks, observe, predict, resample, refine, propose, estimate, initialise), the step's wall
time, the number of live tracks, of initialisation candidates and of peaks in the frame's
maps. The summary gives median, p95 and mean per stage and per frame, and the share of the
frame each stage takes (by mean), so that the biggest stage is the one to work on. In node
mode the rows come from the node's `stage_timing_file` (`from_node_log`), which adds decode,
sync and publish beside the tracker's stages.
"""
import json
from pathlib import Path
from typing import Dict, List

import numpy as np


class StageTimings:
    """Collects one row per frame: stage milliseconds, frame milliseconds, counts."""

    def __init__(self):
        self.frames: List[Dict] = []

    def add(self, tracker, frame_ms: float):
        """Record the step the tracker just finished (frame_ms: its wall time)."""
        counts = getattr(tracker, 'last_counts', {}) or {}
        self.frames.append({'frame_ms': float(frame_ms),
                            'stages': {k: float(v) for k, v in tracker.last_stage_ms.items()},
                            'tracks': int(len(tracker.tracks)),
                            **{k: int(v) for k, v in counts.items()}})

    @classmethod
    def from_node_log(cls, path: Path) -> 'StageTimings':
        """Read the tracker node's `stage_timing_file` (ros.stage_log), one row per frame."""
        timings = cls()
        for line in Path(path).read_text().splitlines():
            row = json.loads(line)
            timings.frames.append({'frame_ms': float(row['frame_ms']),
                                   'stages': row['stages'], 'tracks': int(row['tracks'])})
        return timings

    def stage_names(self) -> List[str]:
        """Stages in the order they first appear."""
        names = []
        for row in self.frames:
            names += [n for n in row['stages'] if n not in names]
        return names

    def summary(self) -> Dict:
        """Statistics per stage (milliseconds; a frame without the stage counts 0)."""
        def stats(values):
            values = np.asarray(values, float)
            if not len(values):
                return {'median': None, 'p95': None, 'mean': None, 'max': None}
            return {'median': float(np.median(values)),
                    'p95': float(np.percentile(values, 95)),
                    'mean': float(values.mean()), 'max': float(values.max())}
        frame = [row['frame_ms'] for row in self.frames]
        total = float(np.sum(frame)) or 1.0
        stages = {}
        for name in self.stage_names():
            values = [row['stages'].get(name, 0.0) for row in self.frames]
            stages[name] = dict(stats(values), share=float(np.sum(values)) / total)
        counts = {}
        for key in ('tracks', 'candidates', 'peaks', 'samples'):
            values = [row[key] for row in self.frames if key in row]
            if values:
                counts[key] = {'mean': float(np.mean(values)), 'max': int(np.max(values))}
        return {'frames': len(self.frames), 'frame_ms': stats(frame), 'stages': stages,
                'counts': counts}

    def table(self) -> str:
        """Human-readable per-stage table."""
        summary = self.summary()
        lines = [f'{"stage":12s} {"median":>8s} {"p95":>8s} {"mean":>8s} {"share":>6s}']
        for name, s in summary['stages'].items():
            lines.append(f'{name:12s} {s["median"]:8.2f} {s["p95"]:8.2f} {s["mean"]:8.2f} '
                         f'{100 * s["share"]:5.1f}%')
        f = summary['frame_ms']
        lines.append(f'{"frame":12s} {f["median"]:8.2f} {f["p95"]:8.2f} {f["mean"]:8.2f} '
                     f'over {summary["frames"]} frames')
        for key, c in summary['counts'].items():
            lines.append(f'{key} per frame: mean {c["mean"]:.2f}, max {c["max"]}')
        return '\n'.join(lines)

    def write(self, path: Path, **context):
        """Write the summary and every frame's row as JSON (context: command, params...)."""
        record = dict(context, summary=self.summary(), per_frame=self.frames)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(record, indent=1))
