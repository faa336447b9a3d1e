# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Diagnostics of the tracker node as a diagnostic_msgs/DiagnosticArray.

One status per camera (input rate, messages received, rejected and missing from frames), one
for the tracking (frames, per-frame latency, tracks, incomplete frames) and one for the input
validation (rejected and dropped messages by reason). Counters are cumulative; rates and
latencies are over a sliding window.
"""
from collections import Counter, deque
from typing import Dict, Hashable, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


def _kv(key: str, value) -> KeyValue:
    if isinstance(value, float):
        value = f'{value:.3f}'
    return KeyValue(key=key, value=str(value))


class TrackerDiagnostics:
    """Collects the node's counters and renders them as DiagnosticArray messages."""

    def __init__(self, cameras: Sequence[Hashable], node_name: str = 'mvbayes_tracker',
                 window: float = 5.0):
        """Track the given cameras; rates and latencies use the last `window` seconds."""
        self.cameras = tuple(cameras)
        self.node_name = node_name
        self.window = float(window)
        self._arrivals: Dict[Hashable, deque] = {c: deque() for c in self.cameras}
        self.received = Counter()
        self.rejected: Dict[Hashable, Counter] = {c: Counter() for c in self.cameras}
        self.rejected_total = Counter()   # reason -> count, all cameras
        self.dropped = Counter()          # synchroniser drops by reason
        self.missing = Counter()          # camera -> frames it was absent from
        self.frames = 0
        self.frames_incomplete = 0
        self.frames_failed = 0
        self._latencies: deque = deque()  # (time, seconds)
        self._frame_times: deque = deque()
        self.tracks = 0
        self.tracks_confirmed = 0
        self.dead_cameras: Sequence[Hashable] = ()
        self._start: Optional[float] = None
        self._reported_rejections = 0

    def _trim(self, queue: deque, now: float):
        """Drop (time, value) entries older than the window."""
        while queue and queue[0][0] < now - self.window:
            queue.popleft()

    def _begin(self, now: float):
        if self._start is None:
            self._start = now

    def record_input(self, camera: Hashable, now: float):
        """Count the arrival of a camera message (valid or not)."""
        self._begin(now)
        self.received[camera] += 1
        if camera in self._arrivals:
            self._arrivals[camera].append((now, None))
            self._trim(self._arrivals[camera], now)

    def record_rejected(self, camera: Optional[Hashable], reason: str):
        """Count a message rejected as bad input, by reason."""
        self.rejected_total[reason] += 1
        if camera in self.rejected:
            self.rejected[camera][reason] += 1

    def record_frame(self, now: float, latency: float, tracks: int, confirmed: int,
                     missing: Sequence[Hashable] = ()):
        """Count a tracked frame; latency runs from its first message's arrival to the output."""
        self._begin(now)
        self.frames += 1
        self.tracks, self.tracks_confirmed = int(tracks), int(confirmed)
        if missing:
            self.frames_incomplete += 1
        for camera in missing:
            self.missing[camera] += 1
        self._latencies.append((now, float(latency)))
        self._frame_times.append((now, None))
        self._trim(self._latencies, now)
        self._trim(self._frame_times, now)

    def record_failed_frame(self):
        """Count a frame on which the tracker raised (it was skipped)."""
        self.frames_failed += 1

    def set_sync_state(self, dropped: Counter, dead_cameras: Sequence[Hashable]):
        """Copy the synchroniser's drop counters and dead cameras."""
        self.dropped = Counter(dropped)
        self.dead_cameras = tuple(dead_cameras)

    def _rate(self, times: deque, now: float) -> float:
        self._trim(times, now)
        span = min(self.window, now - self._start) if self._start is not None else 0.0
        return len(times) / span if span > 0 else 0.0

    def build(self, stamp, now: float) -> DiagnosticArray:
        """Render the current state; stamp is the message header stamp (builtin Time)."""
        array = DiagnosticArray()
        array.header.stamp = stamp
        prefix = f'{self.node_name}: '
        started = self._start is not None and now - self._start >= self.window
        for camera in self.cameras:
            rate = self._rate(self._arrivals[camera], now)
            status = DiagnosticStatus(name=f'{prefix}camera {camera}', hardware_id=str(camera))
            if camera in self.dead_cameras:
                status.level, status.message = WARN, 'no input (camera dead)'
            elif rate == 0.0 and started:
                status.level, status.message = WARN, 'no input'
            elif self.rejected[camera]:
                status.level, status.message = OK, 'receiving (some messages rejected)'
            else:
                status.level, status.message = OK, 'receiving' if rate else 'waiting'
            status.values = [_kv('input_rate_hz', rate), _kv('received', self.received[camera]),
                             _kv('rejected', sum(self.rejected[camera].values())),
                             _kv('missing_from_frames', self.missing[camera])]
            status.values += [_kv(f'rejected_{reason}', count)
                              for reason, count in sorted(self.rejected[camera].items())]
            array.status.append(status)

        latencies = [lat for _, lat in self._latencies]
        tracking = DiagnosticStatus(name=f'{prefix}tracking', hardware_id=self.node_name)
        tracking.level = OK
        tracking.message = f'{self.tracks} tracks'
        if self.frames == 0:
            tracking.message = 'no frames yet'
        if self.frames_failed:
            tracking.level = WARN
            tracking.message += f', {self.frames_failed} frames failed'
        tracking.values = [
            _kv('frames', self.frames),
            _kv('frame_rate_hz', self._rate(self._frame_times, now)),
            _kv('latency_ms_mean', 1e3 * sum(latencies) / len(latencies) if latencies else 0.0),
            _kv('latency_ms_max', 1e3 * max(latencies) if latencies else 0.0),
            _kv('tracks', self.tracks), _kv('tracks_confirmed', self.tracks_confirmed),
            _kv('frames_incomplete', self.frames_incomplete),
            _kv('frames_failed', self.frames_failed),
            _kv('dropped_messages', sum(self.dropped.values())),
        ]
        array.status.append(tracking)

        inputs = DiagnosticStatus(name=f'{prefix}input validation', hardware_id=self.node_name)
        rejections = sum(self.rejected_total.values())
        inputs.level = WARN if rejections > self._reported_rejections else OK
        inputs.message = f'{rejections} rejected, {sum(self.dropped.values())} dropped'
        self._reported_rejections = rejections
        inputs.values = [_kv(f'rejected_{reason}', count)
                         for reason, count in sorted(self.rejected_total.items())]
        inputs.values += [_kv(f'dropped_{reason}', count)
                          for reason, count in sorted(self.dropped.items())]
        array.status.append(inputs)
        return array
