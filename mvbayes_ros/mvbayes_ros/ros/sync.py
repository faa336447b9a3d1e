# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""
Header-stamp synchroniser for N cameras (ROS-free; message_filters is not available here).

Messages are keyed by camera and by their header stamp in integer nanoseconds. A group is
anchored at the oldest pending stamp and takes, per camera, the oldest queued message whose
stamp lies within ``slop`` of the anchor. Groups are emitted in stamp order:

* at once when every camera has a member (``reason='complete'``);
* with the cameras present when every missing camera is either *dead* (nothing received for
  ``camera_timeout`` seconds, or never since the first message of any camera), quarantined
  (below) or, with ``assume_ordered``, has already delivered a later stamp and so dropped this
  frame (``reason='skipped'``);
* with the cameras present once the group has waited ``max_delay`` seconds since its first
  message arrived (``reason='timeout'``); this is what tolerates out-of-order delivery.

**Per-camera clock model.** A stamp *agrees* with the other cameras when it lies within
``jump_threshold`` of the latest stamp of most of the healthy other cameras (the upper bound
grows with the time since that camera's message arrived, so a pause is not a jump). A camera
whose stamp disagrees (its clock jumped back, e.g. to 0, or runs far ahead) is *quarantined*:
its messages are held aside and never reach the queues or move the horizon, the others are
tracked without it, and once it has disagreed for ``announce_delay`` seconds a
``quarantined`` event says so. It leaves quarantine (``quarantine_ended``) after
``release_after`` consecutive agreeing messages, so a camera alternating between two clocks
stays out instead of flapping. Only when a majority of the live cameras move to the same new
clock together does it follow them: back in time (a bag loop) it resets (``time_jump``):
pending groups are dropped, the held messages of the cameras that jumped start the new
timeline, and the cameras still on the old one are not waited for with their old stamps; ahead
(a rig-wide skip, or a node too slow for a fast replay) it takes the new stamps without a reset
(``time_skip``).

Arrival times (``now``) come from the caller's monotonic clock, which keeps the class
deterministic and testable. With ``max_service_gap`` a longer gap between two calls counts as
only that long: the owner was busy (a long frame in a single-threaded executor), not the cameras
silent, so it neither kills cameras nor times out groups. Bad or useless messages are dropped
and counted by reason: ``duplicate`` (same camera and stamp as a queued or already emitted
message), ``late`` (older than the last emitted group: its frame is gone), ``overflow`` (a
camera's queue exceeded ``queue_depth``; the oldest message is dropped), ``unknown_camera``,
``reset`` (pending at a time jump, or a camera's old-timeline stamps after it), ``quarantined``
(from a quarantined camera) and ``superseded`` (a second message of a camera inside an emitted
group's window).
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

    # 'time_jump' | 'time_skip' | 'camera_dead' | 'all_silent' | 'camera_alive' | 'quarantined' |
    # 'quarantine_ended'
    # (and the ClockOffsetMonitor's 'clock_offset' | 'clock_offset_ok')
    kind: str
    camera: Optional[Hashable]
    detail: str


@dataclass
class _Pending:
    stamp_ns: int
    arrival: float
    message: Any


@dataclass
class _Quarantine:
    """A camera whose stamps disagree with the other cameras."""

    since: float               # arrival time it began
    stamp_ns: int              # its latest disagreeing stamp
    detail: str                # why, for logs and diagnostics
    held: deque                # its latest disagreeing messages: a bag loop's first frames
    agreeing: int = 0          # consecutive messages that agreed with the others
    announced: bool = False    # 'quarantined' event sent (after announce_delay)
    dropped: int = 0           # its messages dropped so far


@dataclass
class SyncStats:
    """Counters for diagnostics; all monotonically increasing."""

    received: Counter = field(default_factory=Counter)   # camera -> messages offered
    accepted: Counter = field(default_factory=Counter)   # camera -> messages queued
    emitted: Counter = field(default_factory=Counter)    # camera -> messages in groups
    missed: Counter = field(default_factory=Counter)     # camera -> groups it was absent from
    dropped: Counter = field(default_factory=Counter)    # reason -> messages dropped
    quarantines: Counter = field(default_factory=Counter)  # camera -> times quarantined
    groups_complete: int = 0
    groups_partial: int = 0
    time_jumps: int = 0


class StampSynchronizer:
    """Group per-camera messages by header stamp; see the module docstring for the rules."""

    def __init__(self, cameras: Sequence[Hashable], slop: float, queue_depth: int,
                 max_delay: float, camera_timeout: float = 1.0,
                 jump_threshold: float = 1.0, assume_ordered: bool = True,
                 release_after: int = 3, announce_delay: Optional[float] = None,
                 max_service_gap: Optional[float] = None):
        """
        Create a synchroniser.

        :param cameras: camera keys, in the order groups report missing cameras.
        :param slop: largest stamp difference (s) between members of one group.
        :param queue_depth: messages kept per camera; the oldest is dropped beyond it.
        :param max_delay: longest wait (s, arrival clock) for missing cameras.
        :param camera_timeout: a camera silent this long (s, arrival clock) is not waited for.
        :param jump_threshold: a stamp this much (s) away from the other cameras' disagrees
            with them: that camera is quarantined, or, when most cameras jump together (bag
            loop), the synchroniser is reset.
        :param assume_ordered: a camera that delivered a later stamp is not waited for.
        :param release_after: consecutive agreeing messages that end a quarantine.
        :param announce_delay: seconds a camera must disagree before it is announced as
            quarantined (a bag loop moves all cameras within a frame; default
            min(camera_timeout, max(0.25, 2 max_delay))).
        :param max_service_gap: a gap (s) between calls longer than this counts as this long
            (the caller was busy); None: arrival time is taken as it is.
        """
        cameras = list(cameras)
        if not cameras:
            raise ValueError('the synchroniser needs at least one camera')
        if len(set(cameras)) != len(cameras):
            raise ValueError(f'camera names must be unique, got {cameras}')
        if announce_delay is None:
            announce_delay = min(camera_timeout, max(0.25, 2.0 * max_delay))
        for name, value in (('slop', slop), ('max_delay', max_delay),
                            ('camera_timeout', camera_timeout),
                            ('jump_threshold', jump_threshold),
                            ('announce_delay', announce_delay)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be finite and >= 0, got {value}')
        if max_service_gap is not None and not (math.isfinite(max_service_gap)
                                                and max_service_gap > 0):
            raise ValueError(f'max_service_gap must be finite and > 0, got {max_service_gap}')
        if int(queue_depth) < 1:
            raise ValueError(f'queue_depth must be >= 1, got {queue_depth}')
        if int(release_after) < 1:
            raise ValueError(f'release_after must be >= 1, got {release_after}')
        self.cameras = tuple(cameras)
        self.slop_ns = int(round(slop * NANOSECONDS))
        self.queue_depth = int(queue_depth)
        self.max_delay = float(max_delay)
        self.camera_timeout = float(camera_timeout)
        self.jump_threshold_ns = int(round(jump_threshold * NANOSECONDS))
        self.assume_ordered = bool(assume_ordered)
        self.release_after = int(release_after)
        self.announce_delay = float(announce_delay)
        self.max_service_gap = max_service_gap
        self.stats = SyncStats()
        self._queues = {cam: deque() for cam in self.cameras}
        self._last_arrival: Dict[Hashable, Optional[float]] = {c: None for c in self.cameras}
        self._last_raw_arrival: Dict[Hashable, float] = {c: 0.0 for c in self.cameras}
        self._last_stamp: Dict[Hashable, Optional[int]] = {c: None for c in self.cameras}
        self._last_emitted: Dict[Hashable, Optional[int]] = {c: None for c in self.cameras}
        self._dead = set()
        self._quarantine: Dict[Hashable, _Quarantine] = {}
        # Cameras still on the old timeline after a time jump -> when the jump happened.
        self._awaiting_jump: Dict[Hashable, float] = {}
        self._horizon_ns: Optional[int] = None  # window end of the last emitted group
        self._start: Optional[float] = None  # arrival time of the first message
        self._last_call: Optional[float] = None
        self._raw_now = 0.0
        self._unheard = 0.0  # caller-busy time taken out of the arrival clock
        self._events: List[SyncEvent] = []

    # -- public API ---------------------------------------------------------------------------

    def add(self, camera: Hashable, stamp_ns: int, message: Any, now: float) -> List[SyncGroup]:
        """Offer one message; return the groups that became ready, oldest first."""
        now = self._listening_time(now)
        if self._start is None:
            self._start = now
        if camera not in self._queues:
            self.stats.dropped['unknown_camera'] += 1
            return self._poll(now)
        stamp_ns = int(stamp_ns)
        self.stats.received[camera] += 1
        agrees = self._agrees(camera, stamp_ns, now)
        self._mark_alive(camera, now)
        pending = _Pending(stamp_ns, now, message)
        if camera in self._awaiting_jump:
            if agrees:
                del self._awaiting_jump[camera]
                self._last_stamp[camera] = None  # its old timeline is over
            elif now - self._awaiting_jump[camera] < self.announce_delay:
                self.stats.dropped['reset'] += 1  # the loop has not reached this camera yet
                return self._poll(now)
            else:  # it stays on the old clock: an outlier now
                del self._awaiting_jump[camera]
        if camera in self._quarantine:
            if not self._quarantined_message(camera, pending, agrees, now):
                return self._poll(now)
        elif not agrees:
            if self._moves_majority(camera, stamp_ns, now):
                self._follow_majority(camera, stamp_ns, now, [pending])
            else:
                self._start_quarantine(camera, pending, now)
            return self._poll(now)
        self._accept(camera, pending)
        return self._poll(now)

    def poll(self, now: float) -> List[SyncGroup]:
        """Emit every group that is ready at arrival-clock time ``now`` (call periodically)."""
        return self._poll(self._listening_time(now))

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

    @property
    def quarantined(self) -> Dict[Hashable, str]:
        """Announced quarantined cameras -> why, in camera order."""
        return {c: self._quarantine[c].detail for c in self.cameras
                if c in self._quarantine and self._quarantine[c].announced}

    # -- clock model --------------------------------------------------------------------------

    def _listening_time(self, now: float) -> float:
        """Arrival clock without the gaps during which the caller was busy."""
        if self._last_call is not None and self.max_service_gap is not None:
            gap = now - self._last_call
            if gap > self.max_service_gap:
                self._unheard += gap - self.max_service_gap
        self._last_call = self._raw_now = now
        return now - self._unheard

    def _reference_cameras(self, camera) -> List[Hashable]:
        """Other cameras whose clocks define the common timeline now."""
        return [c for c in self.cameras if c != camera and self._last_stamp[c] is not None
                and c not in self._quarantine and c not in self._dead
                and c not in self._awaiting_jump]

    def _near(self, stamp_ns: int, reference_ns: int, camera) -> bool:
        """Whether a stamp is on the clock of reference_ns, the latest stamp of camera."""
        # Stamps move on while nobody listens too: the real time since that camera's message
        # (not the listening time) widens the bound ahead.
        elapsed = max(0.0, self._raw_now - self._last_raw_arrival[camera])
        ahead = self.jump_threshold_ns + int(elapsed * NANOSECONDS)
        return reference_ns - self.jump_threshold_ns <= stamp_ns <= reference_ns + ahead

    def _agrees(self, camera, stamp_ns: int, now: float) -> bool:
        """Whether the stamp agrees with most healthy other cameras (or its own past)."""
        references = self._reference_cameras(camera)
        if not references:
            if camera in self._quarantine:
                return False  # nothing to agree with: only a majority can release it
            last = self._last_stamp[camera]
            return last is None or self._near(stamp_ns, last, camera)
        votes = sum(self._near(stamp_ns, self._last_stamp[c], c) for c in references)
        return 2 * votes >= len(references)

    def _moves_majority(self, camera, stamp_ns: int, now: float) -> bool:
        """Whether this camera and the quarantined ones on its clock are most live cameras."""
        live = [c for c in self.cameras if c not in self._dead]
        same_clock = 1 + sum(
            1 for c, q in self._quarantine.items() if c != camera and c not in self._dead
            and self._near(stamp_ns, q.stamp_ns, c))
        return 2 * same_clock > len(live)

    def _reference_stamp(self, camera) -> Optional[int]:
        stamps = sorted(self._last_stamp[c] for c in self._reference_cameras(camera))
        if not stamps:
            return self._last_stamp[camera]
        return stamps[len(stamps) // 2]

    def _start_quarantine(self, camera, pending: _Pending, now: float):
        reference = self._reference_stamp(camera)
        if reference is None:
            where = 'disagrees with the other cameras'
        else:
            offset = (pending.stamp_ns - reference) / NANOSECONDS
            where = (f'is {abs(offset):.3f} s {"behind" if offset < 0 else "ahead of"} the '
                     f'{"other cameras" if self._reference_cameras(camera) else "its past"}')
        detail = (f'camera {camera}: header stamp {pending.stamp_ns / NANOSECONDS:.3f} s '
                  f'{where} (sync_jump_threshold {self.jump_threshold_ns / NANOSECONDS:g} s): '
                  'quarantined, tracking without it until its stamps agree with the others')
        quarantine = _Quarantine(now, pending.stamp_ns, detail, deque())
        self._quarantine[camera] = quarantine
        self.stats.quarantines[camera] += 1
        self._hold(quarantine, pending)

    def _hold(self, quarantine: _Quarantine, pending: _Pending):
        if len(quarantine.held) >= self.queue_depth:
            quarantine.held.popleft()
            self._drop_quarantined(quarantine)
        quarantine.held.append(pending)
        quarantine.stamp_ns = pending.stamp_ns

    def _drop_quarantined(self, quarantine: _Quarantine, count: int = 1):
        self.stats.dropped['quarantined'] += count
        quarantine.dropped += count

    def _quarantined_message(self, camera, pending: _Pending, agrees: bool, now: float) -> bool:
        """Handle a quarantined camera's message; True when it was released to go on."""
        quarantine = self._quarantine[camera]
        if not agrees:
            quarantine.agreeing = 0
            self._hold(quarantine, pending)
            if self._moves_majority(camera, pending.stamp_ns, now):
                self._follow_majority(camera, pending.stamp_ns, now, [])
            return False
        quarantine.agreeing += 1
        if quarantine.agreeing < self.release_after:
            self._drop_quarantined(quarantine)
            return False
        del self._quarantine[camera]
        self._drop_quarantined(quarantine, len(quarantine.held))
        self._last_stamp[camera] = None  # restart its clock on the common timeline
        if quarantine.announced:
            self._events.append(SyncEvent(
                'quarantine_ended', camera,
                f'camera {camera}: stamps agree with the other cameras again after '
                f'{now - quarantine.since:.1f} s; tracked again ({quarantine.dropped} '
                'messages dropped while quarantined)'))
        return True

    def _movers(self, camera, stamp_ns: int, extra: list) -> Dict[Hashable, list]:
        """Release the cameras on the clock of stamp_ns; camera -> its held messages."""
        movers = {camera: list(extra)}
        for cam, quarantine in list(self._quarantine.items()):
            if cam == camera or (cam not in self._dead and self._near(
                    stamp_ns, quarantine.stamp_ns, cam)):
                del self._quarantine[cam]
                movers.setdefault(cam, []).extend(quarantine.held)
        return movers

    def _adopt(self, movers: Dict[Hashable, list], stamp_ns: int):
        """Queue the movers' held messages that are on the new clock."""
        for cam, held in movers.items():
            self._last_stamp[cam] = None
            for pending in sorted(held, key=lambda p: p.stamp_ns):
                lo = stamp_ns - self.jump_threshold_ns
                if lo <= pending.stamp_ns <= stamp_ns + self.jump_threshold_ns:
                    self._accept(cam, pending)
                else:
                    self.stats.dropped['quarantined'] += 1

    def _follow_majority(self, camera, stamp_ns: int, now: float, extra: list):
        """Most live cameras moved to a new clock: back in time is a reset, ahead is not.

        Ahead (a rig-wide skip, or a node too slow to keep up with a fast replay) needs no
        reset: older frames still pending are emitted first, the tracks carry on.
        """
        old = self._reference_stamp(camera)
        if old is not None and stamp_ns < old:
            self._time_jump(camera, stamp_ns, now, extra)
            return
        movers = self._movers(camera, stamp_ns, extra)
        self._adopt(movers, stamp_ns)
        names = ', '.join(str(c) for c in self.cameras if c in movers)
        skip = '' if old is None else f' {(stamp_ns - old) / NANOSECONDS:.3f} s'
        self._events.append(SyncEvent(
            'time_skip', camera, f'header stamps moved ahead{skip} on {len(movers)} of '
            f'{len(self.cameras)} cameras ({names}); following them'))

    def _time_jump(self, camera, stamp_ns: int, now: float, extra: list):
        """Reset onto the clock that most cameras moved to; their held messages start it."""
        old = self._reference_stamp(camera)
        jumped = self._movers(camera, stamp_ns, extra)
        dropped = sum(len(q) for q in self._queues.values())
        self.stats.dropped['reset'] += dropped
        self.stats.time_jumps += 1
        for queue in self._queues.values():
            queue.clear()
        self._horizon_ns = None
        for cam in self.cameras:
            self._last_emitted[cam] = None
        self._awaiting_jump = {c: now for c in self.cameras if c not in jumped
                               and self._last_stamp[c] is not None
                               and c not in self._quarantine}
        self._adopt(jumped, stamp_ns)
        moved = 'moved' if old is None else \
            f'jumped back {abs(stamp_ns - old) / NANOSECONDS:.3f} s'
        names = ', '.join(str(c) for c in self.cameras if c in jumped)
        self._events.append(SyncEvent(
            'time_jump', camera,
            f'header stamps {moved} on {len(jumped)} of {len(self.cameras)} cameras ({names}; '
            f'bag loop?); synchroniser reset, {dropped} pending messages dropped'))

    def _accept(self, camera, pending: _Pending):
        """Queue a message on the common timeline (duplicates and late ones are dropped)."""
        stamp_ns = pending.stamp_ns
        last = self._last_stamp[camera]
        self._last_stamp[camera] = stamp_ns if last is None else max(last, stamp_ns)
        queue = self._queues[camera]
        if stamp_ns == self._last_emitted[camera] or any(p.stamp_ns == stamp_ns for p in queue):
            self.stats.dropped['duplicate'] += 1
            return
        if self._horizon_ns is not None and stamp_ns <= self._horizon_ns:
            self.stats.dropped['late'] += 1
            return
        self._insert_sorted(queue, pending)
        self.stats.accepted[camera] += 1
        while len(queue) > self.queue_depth:
            queue.popleft()
            self.stats.dropped['overflow'] += 1

    # -- grouping -----------------------------------------------------------------------------

    def _poll(self, now: float) -> List[SyncGroup]:
        self._update_dead(now)
        self._announce(now)
        groups = []
        while True:
            group = self._try_emit(now)
            if group is None:
                return groups
            groups.append(group)

    @staticmethod
    def _insert_sorted(queue: deque, item: _Pending):
        # Out-of-order arrivals are rare and queues short: a linear scan from the end is cheapest.
        index = len(queue)
        while index > 0 and queue[index - 1].stamp_ns > item.stamp_ns:
            index -= 1
        queue.insert(index, item)

    def _announce(self, now: float):
        for camera in self.cameras:
            quarantine = self._quarantine.get(camera)
            if quarantine is not None and not quarantine.announced \
                    and now - quarantine.since >= self.announce_delay:
                quarantine.announced = True
                self._events.append(SyncEvent('quarantined', camera, quarantine.detail))

    def _mark_alive(self, camera, now: float):
        self._last_arrival[camera] = now
        self._last_raw_arrival[camera] = self._raw_now
        if camera in self._dead:
            self._dead.discard(camera)
            self._events.append(SyncEvent('camera_alive', camera,
                                          f'camera {camera} is delivering again'))

    def _update_dead(self, now: float):
        heard = [self._last_arrival[c] for c in self.cameras if self._last_arrival[c] is not None]
        if len(self.cameras) > 1 and len(heard) == len(self.cameras) and not self._dead and \
                now - max(heard) >= self.camera_timeout:
            # Every camera stopped together (the end of a recording, a stopped driver): one
            # event for the input, not one warning per camera.
            self._dead.update(self.cameras)
            self._events.append(SyncEvent(
                'all_silent', None, f'no camera has sent for {now - max(heard):.2f} s: the '
                'input stopped'))
            return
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
        return camera not in self._dead and camera not in self._quarantine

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
                 min_samples: int = 5, jump_threshold: float = 1.0):
        """Create a monitor for the cameras; tolerance and jump_threshold in seconds (0: off).

        A sample more than jump_threshold off its camera's median is a time jump (bag loop,
        a camera's clock stepping), which the synchroniser handles: that camera starts over.
        """
        if not (math.isfinite(tolerance) and tolerance >= 0):
            raise ValueError(f'tolerance must be finite and >= 0, got {tolerance}')
        self.tolerance = float(tolerance)
        self.min_samples = int(min_samples)
        self.jump_threshold = float(jump_threshold)
        self._samples = {c: deque(maxlen=int(window)) for c in cameras}
        self._offending = set()
        self.exceeded: Counter = Counter()   # camera -> times it left the tolerance
        self.restarts: Counter = Counter()   # camera -> time jumps that restarted it

    def reset(self, camera: Optional[Hashable] = None):
        """Forget the samples of one camera, or of all (after a time jump or bag loop)."""
        for cam in self._samples if camera is None else [camera]:
            if cam in self._samples:
                self._samples[cam].clear()
                self._offending.discard(cam)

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
        sample = now - int(stamp_ns) / NANOSECONDS
        samples = self._samples[camera]
        if self.jump_threshold and samples and \
                abs(sample - sorted(samples)[len(samples) // 2]) > self.jump_threshold:
            self.reset(camera)
            self.restarts[camera] += 1
        samples.append(sample)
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
