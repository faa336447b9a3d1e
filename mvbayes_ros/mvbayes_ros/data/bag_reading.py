# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Read rosbag2 bags of every metadata version (1-9) for playback, without ROS.

`rosbags`' directory reader matches the topics of metadata.yaml to those of the storage files
by name, type *and* recorded QoS. Older rosbag2 releases wrote "infinite" QoS durations
differently in the two places (0 in metadata.yaml version 4, 2147483647 s in the .db3/.mcap),
so nothing matched and the bag read as empty. `BagContents` matches by topic name and type only
and says clearly when a bag that lists messages yields none.

`playback_qos` turns the recorded `offered_qos_profiles` of a topic into the QoS a player
should offer (the rule of `ros2 bag play`), with per-topic overrides in ros2 bag play's
`--qos-profile-overrides-path` YAML layout.
"""
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Sequence, Tuple

RELIABILITIES = ('reliable', 'best_effort')
DURABILITIES = ('volatile', 'transient_local')
HISTORIES = ('keep_last', 'keep_all')
# Transient-local topics (e.g. /tf_static) keep every recorded message for late subscribers,
# up to this many.
MAX_LATCHED_DEPTH = 1000


@dataclass
class BagTopic:
    """One topic of a bag."""

    name: str
    msgtype: str
    message_count: int
    qos: List = field(default_factory=list)   # rosbags Qos of each recorded publisher
    msgdef: str = ''                          # stored ros2msg definition ('' if none)


@dataclass
class PlaybackQos:
    """QoS to publish one topic with (plain strings, mapped to rclpy by the player)."""

    reliability: str = 'reliable'
    durability: str = 'volatile'
    history: str = 'keep_last'
    depth: int = 10


def metadata_version(path) -> Optional[int]:
    """Return the rosbag2 metadata version of a bag folder (None: not readable)."""
    import yaml
    meta = Path(path) / 'metadata.yaml'
    try:
        return int(yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']['version'])
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return None


class BagContents:
    """An open rosbag2 bag (folder with metadata.yaml, or a bare .mcap / .db3 file)."""

    def __init__(self, path):
        from rosbags.rosbag2 import Reader
        self.path = Path(path)
        self.version = metadata_version(self.path) if self.path.is_dir() else None
        try:
            self.reader = Reader(self.path)
            self.reader.open()
        except Exception as err:  # noqa: B902 - rosbags raises several unrelated errors
            raise ValueError(f'cannot open bag {self.path}{self._version_note()}: {err}') \
                from err
        self.topics: Dict[str, BagTopic] = {}
        for conn in self.reader.connections:
            topic = self.topics.setdefault(conn.topic, BagTopic(conn.topic, conn.msgtype, 0))
            if topic.msgtype != conn.msgtype:
                raise ValueError(f'bag {self.path}: topic {conn.topic} has two types, '
                                 f'{topic.msgtype} and {conn.msgtype}')
            topic.message_count += int(conn.msgcount)
            stored = conn.msgdef
            if not topic.msgdef and getattr(stored.format, 'name', '') == 'MSG' and stored.data:
                topic.msgdef = stored.data   # ros2msg text; IDL definitions are not compared
            topic.qos.extend(getattr(conn.ext, 'offered_qos_profiles', None) or [])
        self.message_count = int(self.reader.message_count)
        self.start_ns = int(self.reader.start_time) if self.message_count else None
        self.end_ns = int(self.reader.end_time) if self.message_count else None

    def _version_note(self) -> str:
        return f' (metadata version {self.version})' if self.version is not None else ''

    def messages(self, topics: Sequence[str], start: Optional[int] = None,
                 stop: Optional[int] = None) -> Iterator[Tuple[str, int, bytes]]:
        """Yield (topic, log time ns, CDR bytes) of `topics` in [start, stop), in time order."""
        wanted = {name: self.topics[name].msgtype for name in topics}
        storage = self.reader.storage
        files = getattr(storage, 'storages', None)
        if files is None:   # a bare .mcap / .db3 file: its own connections
            conns = [c for c in self.reader.connections if wanted.get(c.topic) == c.msgtype]
            for conn, log_time, raw in self.reader.messages(conns, start, stop):
                yield conn.topic, log_time, raw
            return
        decompress = None
        if storage.metadata.compression_mode == 'message':
            from rosbags.rosbag2.reader import zstd
            decompress = zstd.decompress
        # The files of a split bag follow each other in time.
        for part in files:
            conns = [c for c in part.connections if wanted.get(c.topic) == c.msgtype]
            if not conns:
                continue
            for conn, log_time, raw in part.messages(conns, start, stop):
                yield conn.topic, log_time, decompress(raw) if decompress else raw

    def check_played(self, topics: Sequence[str], sent: int, windowed: bool):
        """Raise a clear ValueError when playback of `topics` published nothing."""
        if sent:
            return
        listed = sum(self.topics[t].message_count for t in topics)
        if listed and not windowed:
            raise ValueError(
                f'bag {self.path}{self._version_note()}: its metadata lists {listed} messages '
                f'on {", ".join(topics)} but none could be read from its storage files')
        if not listed:
            raise ValueError(f'bag {self.path}{self._version_note()} has no messages on '
                             f'{", ".join(topics)}')
        raise ValueError(f'bag {self.path}: no message in the --start / --end window')

    def close(self):
        """Close the bag."""
        self.reader.close()


def _enum_name(value) -> str:
    return getattr(value, 'name', str(value)).lower()


def playback_qos(recorded: Sequence, message_count: int, depth: int = 10,
                 override: Optional[dict] = None, best_effort: bool = False) -> PlaybackQos:
    """Return the QoS to replay a topic with, from its recorded publishers' profiles.

    As `ros2 bag play`: reliable only if every recorded publisher was reliable (a best-effort
    publisher's subscribers expect losses, and a reliable one matches both kinds of
    subscriber), transient-local only if every one was; a topic recorded without QoS (bags
    of convert_dataset, metadata older than version 4) is reliable and volatile.
    Transient-local topics keep all their messages (up to MAX_LATCHED_DEPTH) for late
    subscribers. `best_effort` makes every topic best effort; `override` (keys reliability,
    durability, history, depth) has the last word.
    """
    qos = PlaybackQos(depth=max(1, int(depth)))
    if recorded:
        reliabilities = {_enum_name(q.reliability) for q in recorded}
        durabilities = {_enum_name(q.durability) for q in recorded}
        if 'best_effort' in reliabilities:
            qos.reliability = 'best_effort'
        if durabilities == {'transient_local'}:
            qos.durability = 'transient_local'
            qos.depth = max(qos.depth, min(int(message_count), MAX_LATCHED_DEPTH))
    if best_effort:
        qos.reliability = 'best_effort'
    for key, value in (override or {}).items():
        if key == 'depth':
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f'QoS override depth must be an integer >= 1, got {value!r}')
            qos.depth = value
            continue
        choices = {'reliability': RELIABILITIES, 'durability': DURABILITIES,
                   'history': HISTORIES}.get(key)
        if choices is None:
            raise ValueError(f'unknown QoS override key {key!r} (use reliability, durability, '
                             'history, depth)')
        if str(value).lower() not in choices:
            raise ValueError(f'QoS override {key}: {value!r} is not one of {list(choices)}')
        setattr(qos, key, str(value).lower())
    return qos


def load_qos_overrides(path) -> Dict[str, dict]:
    """Read a ros2 bag play QoS override file: {topic: {reliability: ..., depth: ...}}."""
    import yaml
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'cannot read QoS overrides {path}: {err}') from err
    if data is None:
        return {}
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise ValueError(f'QoS overrides {path}: expected a mapping topic -> '
                         '{reliability, durability, history, depth}')
    return {str(topic): dict(values) for topic, values in data.items()}
