# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Diagnostics of the tracker node as a diagnostic_msgs/DiagnosticArray.

One status per camera, one for the tracking and one for the input validation. Counters are
cumulative; levels, rates and latencies are judged over the last ``window`` seconds, so a level
raised by a fault returns to OK once the fault is gone:

* camera: ERROR while the synchroniser quarantines it (its clock disagrees with the others) or
  while everything it sent recently was invalid ("rejecting"); WARN while it is *silent*
  (nothing at all arrived for ``silence_timeout`` seconds, judged from arrival times minus the
  time the node spent processing, so a long frame does not make healthy cameras silent), while
  some of its recent messages were rejected, or while gaps in its stamp cadence show messages
  lost on the way (best-effort transport drops large messages without telling anyone);
* tracking: ERROR when *stalled* (valid input arrives but no frame was published for
  ``stall_timeout`` seconds) or when every recent frame failed; WARN when some recent frames
  failed or a quarantined camera is left out;
* input validation: WARN while messages are being rejected or dropped by the synchroniser
  (a bag loop's reset drops are expected and do not count).
"""
from collections import Counter, deque
from typing import Dict, Hashable, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
NANOSECONDS = 1_000_000_000
# Synchroniser drops that are part of normal operation, not a fault to warn about.
EXPECTED_DROPS = ('reset',)


def _kv(key: str, value) -> KeyValue:
    if isinstance(value, float):
        value = f'{value:.3f}'
    elif isinstance(value, bool):
        value = 'true' if value else 'false'
    return KeyValue(key=key, value=str(value))


def _reasons(counter: Counter) -> str:
    return ', '.join(f'{reason} {count}' for reason, count in sorted(counter.items()))


class CadenceGaps:
    """Count messages missing from a camera's stamp cadence (lost before they reached us).

    The cadence is the median of the recent stamp steps (so it follows a changed rate within
    half the history); a step of more than 1.5 periods (and
    at most ``jump_threshold``: beyond that it is a time jump or an outage) counts the frames
    it skipped. A skipped stamp that arrives after all (reordering) is taken back.
    """

    def __init__(self, jump_threshold: float = 1.0, history: int = 15, min_steps: int = 5):
        """Gaps up to jump_threshold seconds count; the period comes from `history` steps."""
        self.jump_threshold_ns = int(jump_threshold * NANOSECONDS)
        self.min_steps = int(min_steps)
        self._steps = deque(maxlen=int(history))
        self._last: Optional[int] = None
        self.lost = 0

    def observe(self, stamp_ns: int) -> int:
        """Record one stamp; return how many messages it shows lost (negative: found again)."""
        stamp_ns = int(stamp_ns)
        if self._last is None or abs(stamp_ns - self._last) > self.jump_threshold_ns:
            self._last = stamp_ns  # first message, or a time jump: start over
            self._steps.clear()
            return 0
        step = stamp_ns - self._last
        if step <= 0:
            if step < 0 and self.lost > 0:  # a stamp counted as lost arrived late
                self.lost -= 1
                return -1
            return 0
        self._last = stamp_ns
        missing = 0
        if len(self._steps) >= self.min_steps:
            period = sorted(self._steps)[len(self._steps) // 2]
            if step > 1.5 * period:
                missing = int(round(step / period)) - 1
                self.lost += missing
        self._steps.append(step)  # every step: the cadence follows a changed rate
        return missing


class TrackerDiagnostics:
    """Collects the node's counters and renders them as DiagnosticArray messages."""

    def __init__(self, cameras: Sequence[Hashable], node_name: str = 'mvbayes_tracker',
                 window: float = 5.0, silence_timeout: float = 1.0,
                 stall_timeout: Optional[float] = None, jump_threshold: float = 1.0):
        """Track the given cameras; levels, rates and latencies use the last `window` seconds.

        silence_timeout: a camera with no message for this long is silent; stall_timeout:
        inputs without a published frame for this long is a stall (default
        max(2 s, 2 silence_timeout)); jump_threshold: stamp gaps beyond it are not losses.
        """
        self.cameras = tuple(cameras)
        self.node_name = node_name
        self.window = float(window)
        self.silence_timeout = float(silence_timeout)
        self.stall_timeout = float(stall_timeout if stall_timeout is not None
                                   else max(2.0, 2.0 * self.silence_timeout))
        self._keep = max(self.window, self.stall_timeout)
        self._arrivals: Dict[Hashable, deque] = {c: deque() for c in self.cameras}
        self._input_rejections: Dict[Hashable, deque] = {c: deque() for c in self.cameras}
        self._last_arrival: Dict[Hashable, Optional[float]] = {c: None for c in self.cameras}
        self._busy_at_arrival: Dict[Hashable, float] = {c: 0.0 for c in self.cameras}
        self._cadence = {c: CadenceGaps(jump_threshold) for c in self.cameras}
        self._losses: Dict[Hashable, deque] = {c: deque() for c in self.cameras}
        self.received = Counter()
        self.rejected: Dict[Hashable, Counter] = {c: Counter() for c in self.cameras}
        self.rejected_total = Counter()   # reason -> count, all cameras
        self._rejections = deque()        # (time, camera, reason)
        self.dropped = Counter()          # synchroniser drops by reason
        self._drops = deque()             # (time, reason, count)
        self.missing = Counter()          # camera -> frames it was absent from
        self.frames = 0
        self.frames_incomplete = 0
        self.frames_failed = 0
        self._failures = deque()          # (time, None)
        self._latencies: deque = deque()  # (time, seconds)
        self._frame_times: deque = deque()
        self._last_frame: Optional[float] = None
        self._busy = 0.0                  # seconds spent processing frames, in total
        self.tracks = 0
        self.tracks_confirmed = 0
        self.dead_cameras: Sequence[Hashable] = ()
        self.quarantined: Dict[Hashable, str] = {}
        self.time_jumps = 0
        self._start: Optional[float] = None
        self._latest = 0.0

    # -- recording ----------------------------------------------------------------------------

    def _trim(self, queue: deque, now: float, keep: Optional[float] = None):
        """Drop (time, ...) entries older than the window (or `keep` seconds)."""
        limit = now - (self._keep if keep is None else keep)
        while queue and queue[0][0] < limit:
            queue.popleft()

    def _begin(self, now: float):
        if self._start is None:
            self._start = now
        self._latest = max(self._latest, now)

    @property
    def busy_seconds(self) -> float:
        """Seconds the node spent processing frames so far (it listened to nothing then)."""
        return self._busy

    def lost(self, camera: Hashable) -> int:
        """Messages of a camera missing from its stamp cadence (an estimate)."""
        return self._cadence[camera].lost

    def record_input(self, camera: Hashable, now: float, stamp_ns: Optional[int] = None):
        """Count the arrival of a camera message (valid or not), with its header stamp."""
        self._begin(now)
        self.received[camera] += 1
        if camera not in self._arrivals:
            return
        self._arrivals[camera].append((now, None))
        self._trim(self._arrivals[camera], now)
        self._last_arrival[camera] = now
        self._busy_at_arrival[camera] = self._busy
        if stamp_ns is not None:
            lost = self._cadence[camera].observe(stamp_ns)
            if lost:
                self._losses[camera].append((now, lost))
        self._trim(self._losses[camera], now)

    def record_rejected(self, camera: Optional[Hashable], reason: str,
                        now: Optional[float] = None, counts_input: bool = True):
        """Count a message rejected as bad input, by reason.

        counts_input: the message was one of the camera's inputs (recorded with record_input),
        so a camera whose inputs are all rejected is "rejecting"; camera_info is not.
        """
        now = self._latest if now is None else now
        self._begin(now)
        self.rejected_total[reason] += 1
        self._rejections.append((now, camera, reason))
        self._trim(self._rejections, now)
        if camera in self.rejected:
            self.rejected[camera][reason] += 1
            if counts_input:
                self._input_rejections[camera].append((now, reason))
                self._trim(self._input_rejections[camera], now)

    def record_frame(self, now: float, latency: float, tracks: int, confirmed: int,
                     missing: Sequence[Hashable] = (), busy: float = 0.0):
        """Count a published frame; latency from its first message's arrival to the output.

        busy: seconds the node spent on it (not listening to the cameras meanwhile).
        """
        self._begin(now)
        self.frames += 1
        self._last_frame = now
        self._busy += max(0.0, float(busy))
        self.tracks, self.tracks_confirmed = int(tracks), int(confirmed)
        if missing:
            self.frames_incomplete += 1
        for camera in missing:
            self.missing[camera] += 1
        self._latencies.append((now, float(latency)))
        self._frame_times.append((now, None))
        self._trim(self._latencies, now)
        self._trim(self._frame_times, now)

    def record_failed_frame(self, now: Optional[float] = None, busy: float = 0.0):
        """Count a frame on which the tracker raised (it was skipped)."""
        now = self._latest if now is None else now
        self._begin(now)
        self.frames_failed += 1
        self._busy += max(0.0, float(busy))
        self._failures.append((now, None))
        self._trim(self._failures, now)

    def set_sync_state(self, dropped: Counter, dead_cameras: Sequence[Hashable],
                       quarantined: Optional[Dict[Hashable, str]] = None,
                       time_jumps: Optional[int] = None, now: Optional[float] = None):
        """Copy the synchroniser's drop counters, dead and quarantined cameras, time jumps."""
        now = self._latest if now is None else now
        for reason, count in Counter(dropped).items():
            new = count - self.dropped.get(reason, 0)
            if new > 0:
                self._drops.append((now, reason, new))
        self._trim(self._drops, now)
        self.dropped = Counter(dropped)
        self.dead_cameras = tuple(dead_cameras)
        self.quarantined = dict(quarantined or {})
        if time_jumps is not None:
            self.time_jumps = int(time_jumps)

    # -- judging ------------------------------------------------------------------------------

    def silent_for(self, camera: Hashable, now: float) -> Optional[float]:
        """Seconds without any message from the camera, less the node's processing time."""
        last = self._last_arrival[camera]
        if last is None:
            return None
        return max(0.0, (now - last) - (self._busy - self._busy_at_arrival[camera]))

    @staticmethod
    def _recent(queue: deque, now: float, seconds: float) -> list:
        return [entry for entry in queue if entry[0] >= now - seconds]

    def _rate(self, times: deque, now: float) -> float:
        self._trim(times, now)
        span = min(self.window, now - self._start) if self._start is not None else 0.0
        return len(self._recent(times, now, self.window)) / span if span > 0 else 0.0

    def _camera_status(self, camera, prefix: str, now: float) -> DiagnosticStatus:
        status = DiagnosticStatus(name=f'{prefix}camera {camera}', hardware_id=str(camera))
        rate = self._rate(self._arrivals[camera], now)
        arrivals = len(self._recent(self._arrivals[camera], now, self.window))
        rejections = Counter(r for _, r in self._recent(self._input_rejections[camera], now,
                                                        self.window))
        lost = sum(n for _, n in self._recent(self._losses[camera], now, self.window))
        silent = self.silent_for(camera, now)
        running = self._start is not None and now - self._start >= self.silence_timeout
        if camera in self.quarantined:
            status.level = ERROR
            status.message = 'quarantined: ' + self.quarantined[camera]
        elif silent is None and running:
            status.level, status.message = WARN, 'silent: nothing received'
        elif silent is not None and silent >= self.silence_timeout:
            status.level, status.message = WARN, f'silent for {silent:.1f} s'
        elif arrivals and sum(rejections.values()) >= arrivals:
            status.level = ERROR
            status.message = (f'rejecting: all {arrivals} messages of the last '
                              f'{self.window:g} s invalid ({_reasons(rejections)})')
        elif rejections:
            status.level = WARN
            status.message = (f'receiving, {sum(rejections.values())} of {arrivals} messages '
                              f'of the last {self.window:g} s rejected ({_reasons(rejections)})')
        elif lost > 0:
            status.level = WARN
            status.message = (f'receiving, {lost} messages lost in the last {self.window:g} s '
                              '(gaps in the stamp cadence)')
        else:
            status.level, status.message = OK, 'receiving' if arrivals else 'waiting'
        status.values = [
            _kv('input_rate_hz', rate), _kv('received', self.received[camera]),
            _kv('rejected', sum(self.rejected[camera].values())),
            _kv('missing_from_frames', self.missing[camera]),
            _kv('lost_stamp_gaps', self.lost(camera)),
            _kv('silent_s', -1.0 if silent is None else silent),
            _kv('quarantined', camera in self.quarantined),
            _kv('waited_for', camera not in self.dead_cameras and camera not in self.quarantined),
        ]
        status.values += [_kv(f'rejected_{reason}', count)
                          for reason, count in sorted(self.rejected[camera].items())]
        return status

    def _valid_input_within(self, now: float, seconds: float) -> bool:
        for camera in self.cameras:
            arrivals = len(self._recent(self._arrivals[camera], now, seconds))
            if arrivals > len(self._recent(self._input_rejections[camera], now, seconds)):
                return True
        return False

    def _tracking_status(self, prefix: str, now: float) -> DiagnosticStatus:
        tracking = DiagnosticStatus(name=f'{prefix}tracking', hardware_id=self.node_name)
        failures = len(self._recent(self._failures, now, self.window))
        frames = len(self._recent(self._frame_times, now, self.window))
        since_frame = None if self._last_frame is None else now - self._last_frame
        waited = since_frame if since_frame is not None else \
            (now - self._start if self._start is not None else 0.0)
        stalled = waited >= self.stall_timeout and \
            self._valid_input_within(now, self.stall_timeout)
        tracking.level = OK
        tracking.message = f'{self.tracks} tracks' if self.frames else 'no frames yet'
        notes = []
        if stalled:
            tracking.level = ERROR
            notes.append(f'stalled: input arrives but no frame published for {waited:.1f} s')
        if failures and not frames:
            tracking.level = ERROR
            notes.append(f'failing: all {failures} frames of the last {self.window:g} s failed')
        elif failures:
            tracking.level = max(tracking.level, WARN)
            notes.append(f'{failures} of {failures + frames} frames of the last '
                         f'{self.window:g} s failed')
        if self.quarantined:
            tracking.level = max(tracking.level, WARN)
            names = ', '.join(str(c) for c in self.quarantined)
            notes.append(f'tracking without quarantined camera(s) {names}')
        if notes:
            tracking.message += '; ' + '; '.join(notes)
        latencies = [lat for _, lat in self._recent(self._latencies, now, self.window)]
        tracking.values = [
            _kv('frames', self.frames),
            _kv('frame_rate_hz', self._rate(self._frame_times, now)),
            _kv('latency_ms_mean', 1e3 * sum(latencies) / len(latencies) if latencies else 0.0),
            _kv('latency_ms_max', 1e3 * max(latencies) if latencies else 0.0),
            _kv('tracks', self.tracks), _kv('tracks_confirmed', self.tracks_confirmed),
            _kv('frames_incomplete', self.frames_incomplete),
            _kv('frames_failed', self.frames_failed),
            _kv('frames_failed_recent', failures),
            _kv('seconds_since_last_frame', -1.0 if since_frame is None else since_frame),
            _kv('stalled', stalled),
            _kv('time_jumps', self.time_jumps),
            _kv('quarantined_cameras', len(self.quarantined)),
            _kv('dropped_messages', sum(self.dropped.values())),
        ]
        return tracking

    def _validation_status(self, prefix: str, now: float) -> DiagnosticStatus:
        inputs = DiagnosticStatus(name=f'{prefix}input validation', hardware_id=self.node_name)
        recent_rejected = len(self._recent(self._rejections, now, self.window))
        recent_drops = Counter()
        for _, reason, count in self._recent(self._drops, now, self.window):
            if reason not in EXPECTED_DROPS:
                recent_drops[reason] += count
        rejections = sum(self.rejected_total.values())
        if recent_rejected or recent_drops:
            inputs.level = WARN
            inputs.message = (f'{recent_rejected} rejected, {sum(recent_drops.values())} '
                              f'dropped in the last {self.window:g} s')
            if recent_drops:
                inputs.message += f' ({_reasons(recent_drops)})'
        else:
            inputs.level = OK
            inputs.message = (f'{rejections} rejected, {sum(self.dropped.values())} dropped '
                              'in total')
        lost = sum(self.lost(c) for c in self.cameras)
        inputs.values = [_kv(f'rejected_{reason}', count)
                         for reason, count in sorted(self.rejected_total.items())]
        inputs.values += [_kv(f'dropped_{reason}', count)
                          for reason, count in sorted(self.dropped.items())]
        if lost:
            inputs.values.append(_kv('lost_stamp_gaps', lost))
        return inputs

    def build(self, stamp, now: float) -> DiagnosticArray:
        """Render the current state; stamp is the message header stamp (builtin Time)."""
        array = DiagnosticArray()
        array.header.stamp = stamp
        prefix = f'{self.node_name}: '
        for camera in self.cameras:
            array.status.append(self._camera_status(camera, prefix, now))
        array.status.append(self._tracking_status(prefix, now))
        array.status.append(self._validation_status(prefix, now))
        return array
