# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Account for every frame of a lock-step run: tracked and recorded, or why not.

Lock step (replay --step-topic) is meant to track every frame. After a run, each frame the
replay published is either in the recorder's output or is reported with the reason it is not:
the tracker gave no answer within the step timeout (it dropped or failed the frame: its log and
/diagnostics say which), or the tracker answered but the recorder did not receive it.
"""
import json
from pathlib import Path
from typing import Dict, Iterable, List

NO_ANSWER = 'no answer from the tracker within the step timeout (dropped or failed there)'
NOT_RECORDED = 'the tracker answered, but the recorder did not receive it'
NOT_PUBLISHED = 'replay did not publish it'


def _frames(stamps: Iterable[float], rate: float) -> List[int]:
    return [int(round(float(s) * rate)) for s in stamps]


def unaccounted_frames(expected: Iterable[int], records_path: Path, step_report: Path,
                       rate: float) -> Dict[int, str]:
    """Return {frame: reason} for every expected frame missing from the records.

    Frames are numbered as the bag converter stamps them (round(stamp * rate)); `expected` are
    those numbers, the records' `stamp` field and the replay's step report are mapped the same
    way.
    """
    recorded = set()
    if Path(records_path).is_file():
        for line in Path(records_path).read_text().splitlines():
            if line.strip():
                recorded.add(int(round(json.loads(line)['stamp'] * rate)))
    report = {}
    if Path(step_report).is_file() and Path(step_report).read_text().strip():
        report = json.loads(Path(step_report).read_text())
    answered = set(_frames(report.get('answered', []), rate))
    unanswered = set(_frames(report.get('unanswered', []), rate))
    missing = {}
    for frame in expected:
        if frame in recorded:
            continue
        if frame in unanswered:
            missing[frame] = NO_ANSWER
        elif frame in answered:
            missing[frame] = NOT_RECORDED
        else:
            missing[frame] = NOT_PUBLISHED
    return missing


def describe(missing: Dict[int, str], limit: int = 10) -> str:
    """One line per reason with the frames it concerns."""
    by_reason: Dict[str, List[int]] = {}
    for frame, reason in sorted(missing.items()):
        by_reason.setdefault(reason, []).append(frame)
    parts = []
    for reason, frames in by_reason.items():
        shown = ', '.join(str(f) for f in frames[:limit])
        more = f' and {len(frames) - limit} more' if len(frames) > limit else ''
        parts.append(f'{len(frames)} frames ({shown}{more}): {reason}')
    return '; '.join(parts)
