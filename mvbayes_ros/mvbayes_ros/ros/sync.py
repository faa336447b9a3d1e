# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""
Header-stamp synchroniser for N cameras (ROS-free; message_filters is not available here).

Messages are keyed by camera and by their header stamp in integer nanoseconds. A group is
anchored at the oldest pending stamp and takes, per camera, the oldest queued message whose
stamp lies within ``slop`` of the anchor. Groups are emitted in stamp order:

* at once when every camera has a member (``reason='complete'``);
* with the cameras present when every missing camera is either *dead* (nothing received for
  ``camera_timeout`` seconds, or never since the first message of any camera) or, with
  ``assume_ordered``, has already delivered a later stamp and so dropped this frame
  (``reason='skipped'``);
* with the cameras present once the group has waited ``max_delay`` seconds since its first
  message arrived (``reason='timeout'``); this is what tolerates out-of-order delivery.

Arrival times (``now``) come from the caller's monotonic clock, which keeps the class
deterministic and testable. Bad or useless messages are dropped and counted by reason:
``duplicate`` (same camera and stamp as a queued or already emitted message), ``late`` (older
than the last emitted group: its frame is gone), ``overflow`` (a camera's queue exceeded
``queue_depth``; the oldest message is dropped), ``unknown_camera``, ``reset`` (pending when a
backward stamp jump, e.g. a looping bag, reset the synchroniser) and ``superseded`` (a second
message of a camera inside an emitted group's window).
"""
from collections import Counter, deque
from dataclasses import dataclass, field
import math
from typing import Any, Dict, Hashable, List, Optional, Sequence, Tuple

NANOSECONDS = 1_000_000_000


@dataclass
class SyncGroup:
    """One synchronised set of per-camera messages."""

    stamp_ns: int                 # anchor: the oldest member's stamp
    messages: Dict[Hashable, Any]  # camera -> message, only cameras present
    stamps_ns: Dict[Hashable, int]  # camera -> its member's stamp
    missing: Tuple[Hashable, ...]   # cameras without a member, in camera order
    reason: str                   # 'complete' | 'skipped' | 'timeout'

    @property
    def complete(self) -> bool:
        """Whether every camera contributed a message."""
        return not self.missing

    @property
    def stamp(self) -> float:
        """Anchor stamp in seconds."""
        return self.stamp_ns / NANOSECONDS


@dataclass
class SyncEvent:
    """Something the owner should log once (not per frame)."""

    kind: str                 # 'time_jump' | 'camera_dead' | 'camera_alive'
    camera: Optional[Hashable]
    detail: str


@dataclass
class _Pending:
    stamp_ns: int
    arrival: float
    message: Any


@dataclass
class SyncStats:
    """Counters for diagnostics; all monotonically increasing."""

    received: Counter = field(default_factory=Counter)   # camera -> messages offered
    accepted: Counter = field(default_factory=Counter)   # camera -> messages queued
    emitted: Counter = field(default_factory=Counter)    # camera -> messages in groups
    missed: Counter = field(default_factory=Counter)     # camera -> groups it was absent from
    dropped: Counter = field(default_factory=Counter)    # reason -> messages dropped
    groups_complete: int = 0
    groups_partial: int = 0
    time_jumps: int = 0


class StampSynchronizer:
    """Group per-camera messages by header stamp; see the module docstring for the rules."""

    def __init__(self, cameras: Sequence[Hashable], slop: float, queue_depth: int,
                 max_delay: float, camera_timeout: float = 1.0,
                 jump_threshold: float = 1.0, assume_ordered: bool = True):
        """
        Create a synchroniser.

        :param cameras: camera keys, in the order groups report missing cameras.
        :param slop: largest stamp difference (s) between members of one group.
        :param queue_depth: messages kept per camera; the oldest is dropped beyond it.
        :param max_delay: longest wait (s, arrival clock) for missing cameras.
        :param camera_timeout: a camera silent this long (s, arrival clock) is not waited for.
        :param jump_threshold: a stamp this much (s) older than the camera's last one is a
            backward time jump (bag loop) and resets the synchroniser.
        :param assume_ordered: a camera that delivered a later stamp is not waited for.
        """
        cameras = list(cameras)
        if not cameras:
            raise ValueError('the synchroniser needs at least one camera')
        if len(set(cameras)) != len(cameras):
            raise ValueError(f'camera names must be unique, got {cameras}')
        for name, value in (('slop', slop), ('max_delay', max_delay),
                            ('camera_timeout', camera_timeout),
                            ('jump_threshold', jump_threshold)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be finite and >= 0, got {value}')
        if int(queue_depth) < 1:
            raise ValueError(f'queue_depth must be >= 1, got {queue_depth}')
        self.cameras = tuple(cameras)
        self.slop_ns = int(round(slop * NANOSECONDS))
        self.queue_depth = int(queue_depth)
        self.max_delay = float(max_delay)
        self.camera_timeout = float(camera_timeout)
        self.jump_threshold_ns = int(round(jump_threshold * NANOSECONDS))
        self.assume_ordered = bool(assume_ordered)
        self.stats = SyncStats()
        self._queues = {cam: deque() for cam in self.cameras}
        self._last_arrival: Dict[Hashable, Optional[float]] = {c: None for c in self.cameras}
        self._last_stamp: Dict[Hashable, Optional[int]] = {c: None for c in self.cameras}
        self._last_emitted: Dict[Hashable, Optional[int]] = {c: None for c in self.cameras}
        self._dead = set()
        # Cameras still on the old timeline after a jump: their old-timeline stamps are dropped.
        self._awaiting_jump = set()
        self._horizon_ns: Optional[int] = None  # window end of the last emitted group
        self._start: Optional[float] = None  # arrival time of the first message
        self._events: List[SyncEvent] = []

    # -- public API ---------------------------------------------------------------------------

    def add(self, camera: Hashable, stamp_ns: int, message: Any, now: float) -> List[SyncGroup]:
        """Offer one message; return the groups that became ready, oldest first."""
        if self._start is None:
            self._start = now
        if camera not in self._queues:
            self.stats.dropped['unknown_camera'] += 1
            return self.poll(now)
        stamp_ns = int(stamp_ns)
        self.stats.received[camera] += 1
        if self._is_backward_jump(camera, stamp_ns):
            self._reset(camera, stamp_ns)
        if camera in self._awaiting_jump:
            if self._last_stamp[camera] is not None and \
                    stamp_ns >= self._last_stamp[camera] - self.jump_threshold_ns:
                # Still the old timeline of a camera whose bag loop has not reached it yet.
                self._mark_alive(camera, now)
                self.stats.dropped['reset'] += 1
                return self.poll(now)
            self._awaiting_jump.discard(camera)
            self._last_stamp[camera] = None
        self._mark_alive(camera, now)
        self._last_stamp[camera] = stamp_ns if self._last_stamp[camera] is None \
            else max(self._last_stamp[camera], stamp_ns)
        queue = self._queues[camera]
        if stamp_ns == self._last_emitted[camera] or any(p.stamp_ns == stamp_ns for p in queue):
            self.stats.dropped['duplicate'] += 1
            return self.poll(now)
        if self._horizon_ns is not None and stamp_ns <= self._horizon_ns:
            self.stats.dropped['late'] += 1
            return self.poll(now)
        self._insert_sorted(queue, _Pending(stamp_ns, now, message))
        self.stats.accepted[camera] += 1
        while len(queue) > self.queue_depth:
            queue.popleft()
            self.stats.dropped['overflow'] += 1
        return self.poll(now)

    def poll(self, now: float) -> List[SyncGroup]:
        """Emit every group that is ready at arrival-clock time ``now`` (call periodically)."""
        self._update_dead(now)
        groups = []
        while True:
            group = self._try_emit(now)
            if group is None:
                return groups
            groups.append(group)

    def drain_events(self) -> List[SyncEvent]:
        """Return and forget the events since the last call."""
        events, self._events = self._events, []
        return events

    def pending(self) -> Dict[Hashable, int]:
        """Queued messages per camera."""
        return {cam: len(q) for cam, q in self._queues.items()}

    @property
    def dead_cameras(self) -> Tuple[Hashable, ...]:
        """Cameras currently considered dead, in camera order."""
        return tuple(c for c in self.cameras if c in self._dead)

    # -- internals ----------------------------------------------------------------------------

    @staticmethod
    def _insert_sorted(queue: deque, item: _Pending):
        # Out-of-order arrivals are rare and queues short: a linear scan from the end is cheapest.
        index = len(queue)
        while index > 0 and queue[index - 1].stamp_ns > item.stamp_ns:
            index -= 1
        queue.insert(index, item)

    def _is_backward_jump(self, camera, stamp_ns: int) -> bool:
        last = self._last_stamp[camera]
        return (last is not None and camera not in self._awaiting_jump
                and stamp_ns < last - self.jump_threshold_ns)

    def _reset(self, camera, stamp_ns: int):
        dropped = sum(len(q) for q in self._queues.values())
        self.stats.dropped['reset'] += dropped
        self.stats.time_jumps += 1
        for queue in self._queues.values():
            queue.clear()
        last = self._last_stamp[camera]
        self._events.append(SyncEvent(
            'time_jump', camera,
            f'stamp jumped back {(last - stamp_ns) / NANOSECONDS:.3f} s on camera {camera} '
            f'(bag loop?); synchroniser reset, {dropped} pending messages dropped'))
        self._horizon_ns = None
        for cam in self.cameras:
            self._last_emitted[cam] = None
        self._awaiting_jump = {c for c in self.cameras
                               if c != camera and self._last_stamp[c] is not None
                               and self._last_stamp[c] > stamp_ns + self.jump_threshold_ns}
        self._last_stamp[camera] = None

    def _mark_alive(self, camera, now: float):
        self._last_arrival[camera] = now
        if camera in self._dead:
            self._dead.discard(camera)
            self._events.append(SyncEvent('camera_alive', camera,
                                          f'camera {camera} is delivering again'))

    def _update_dead(self, now: float):
        for cam in self.cameras:
            last = self._last_arrival[cam]
            # A camera never heard from counts from the first message of any camera.
            since = self._start if last is None else last
            if cam in self._dead or since is None or now - since < self.camera_timeout:
                continue
            self._dead.add(cam)
            what = 'never received' if last is None else f'silent for {now - last:.2f} s'
            self._events.append(SyncEvent(
                'camera_dead', cam, f'camera {cam} {what}; tracking without it'))

    def _waitable(self, camera) -> bool:
        """Whether a group should wait for this camera at all."""
        return camera not in self._dead

    def _try_emit(self, now: float) -> Optional[SyncGroup]:
        heads = [q[0].stamp_ns for q in self._queues.values() if q]
        if not heads:
            return None
        anchor = min(heads)
        window_end = anchor + self.slop_ns
        members: Dict[Hashable, _Pending] = {}
        for cam, queue in self._queues.items():
            if queue and queue[0].stamp_ns <= window_end:
                members[cam] = queue[0]
        missing = tuple(c for c in self.cameras if c not in members)
        if not missing:
            reason = 'complete'
        else:
            first_arrival = min(p.arrival for p in members.values())
            waiting = [c for c in missing if self._waitable(c) and not (
                self.assume_ordered and self._queues[c]
                and self._queues[c][-1].stamp_ns > window_end)]
            if not waiting:
                reason = 'skipped'
            elif now - first_arrival >= self.max_delay:
                reason = 'timeout'
            else:
                return None
        for cam, member in members.items():
            self._queues[cam].popleft()
            self._last_emitted[cam] = member.stamp_ns
            self.stats.emitted[cam] += 1
        for cam in missing:
            self.stats.missed[cam] += 1
        for queue in self._queues.values():
            while queue and queue[0].stamp_ns <= window_end:
                queue.popleft()
                self.stats.dropped['superseded'] += 1
        self._horizon_ns = window_end
        if missing:
            self.stats.groups_partial += 1
        else:
            self.stats.groups_complete += 1
        return SyncGroup(anchor, {c: m.message for c, m in members.items()},
                         {c: m.stamp_ns for c, m in members.items()}, missing, reason)


class ClockOffsetMonitor:
    """Detect a camera whose stamps run off the others' (clock offset between machines).

    Per camera it keeps the median, over its last ``window`` messages, of arrival time minus
    header stamp; that is the camera's clock offset plus its delivery latency, on whatever
    arrival clock the caller uses (only differences between cameras matter, so bag stamps and
    a monotonic clock work). A camera whose median differs from the median over all reporting
    cameras by more than ``tolerance`` seconds is out of tolerance: :meth:`observe` returns a
    warning once when it leaves the tolerance and a note once when it is back. ``tolerance``
    0 switches the monitor off.
    """

    def __init__(self, cameras: Sequence[Hashable], tolerance: float, window: int = 25,
                 min_samples: int = 5):
        """Create a monitor for the cameras; tolerance in seconds (0: off)."""
        if not (math.isfinite(tolerance) and tolerance >= 0):
            raise ValueError(f'tolerance must be finite and >= 0, got {tolerance}')
        self.tolerance = float(tolerance)
        self.min_samples = int(min_samples)
        self._samples = {c: deque(maxlen=int(window)) for c in cameras}
        self._offending = set()
        self.exceeded: Counter = Counter()   # camera -> times it left the tolerance

    def offsets(self) -> Dict[Hashable, float]:
        """Camera -> its median (arrival - stamp) minus the median over cameras (s)."""
        medians = {c: float(sorted(s)[len(s) // 2]) for c, s in self._samples.items()
                   if len(s) >= self.min_samples}
        if len(medians) < 2:
            return {}
        values = sorted(medians.values())
        reference = values[len(values) // 2] if len(values) % 2 else \
            0.5 * (values[len(values) // 2 - 1] + values[len(values) // 2])
        return {c: m - reference for c, m in medians.items()}

    def observe(self, camera: Hashable, stamp_ns: int, now: float) -> Optional[SyncEvent]:
        """Record one message; return an event when the camera leaves or re-enters tolerance."""
        if not self.tolerance or camera not in self._samples:
            return None
        self._samples[camera].append(now - int(stamp_ns) / NANOSECONDS)
        offset = self.offsets().get(camera)
        if offset is None:
            return None
        if abs(offset) > self.tolerance and camera not in self._offending:
            self._offending.add(camera)
            self.exceeded[camera] += 1
            behind = 'behind' if offset > 0 else 'ahead of'
            return SyncEvent(
                'clock_offset', camera,
                f'camera {camera}: header stamps run {abs(offset):.3f} s {behind} the other '
                f'cameras (tolerance clock_offset_tolerance={self.tolerance:g} s): the clocks '
                'of the machines are not synchronised (chrony/PTP) or this camera is that '
                'much more delayed; frames are grouped by stamp within sync_slop only')
        if abs(offset) <= 0.5 * self.tolerance and camera in self._offending:
            self._offending.discard(camera)
            return SyncEvent('clock_offset_ok', camera,
                             f'camera {camera}: stamps back within {self.tolerance:g} s of the '
                             f'other cameras (offset {offset:+.3f} s)')
        return None
