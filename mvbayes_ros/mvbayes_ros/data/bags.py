# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Convert a multi-camera dataset into a rosbag2 bag (MCAP) with the `rosbags` library.

No ROS installation is needed: the project's own message types are registered in a rosbags
typestore from the `.msg` files of the `mvbayes_msgs` package.

Bag layout (one message per camera per frame, all of a frame with the same stamp):

- `/<ns>/camera_info` (sensor_msgs/msg/CameraInfo): K, D (plumb_bob, 5 coefficients), R = I,
  P = K [I | 0], image size; frame_id `<ns>_optical_frame`. Sent every frame, as a camera
  driver does, so a node that starts late still gets it.
- `/<ns>/part_fields` (mvbayes_msgs/msg/PartFields): the frame's part fields, uint8 encoding by
  default (conf = q / 255, paf = (q - 128) / 127; 4x smaller than float32).
- `/dataset/frame` (std_msgs/msg/Header): stamp of the frame and, in frame_id, the dataset
  frame number as a decimal string (e.g. "300"), for recorders that want the frame number.

`<ns>` is the camera's ROS namespace (the rule of `ros.conversions.camera_namespace`: "0" ->
"cam0"). Stamps (header and bag log time) are dataset frame number / frame rate seconds, so
frame = round(stamp * frame_rate): Shelf frame 300 at 25 Hz is stamped 12.000 s. The bag's
metadata custom_data holds `mvbayes.dataset`, `mvbayes.frame_rate`, `mvbayes.first_frame`,
`mvbayes.num_frames`, `mvbayes.cameras`. MCAP chunks are zstd-compressed (the fields are
mostly zeros: the Shelf bag shrinks from ~0.8 GB to tens of MB).
"""
from dataclasses import dataclass
import os
from pathlib import Path
import re
import shutil
import time
from typing import Callable, List, Optional, Protocol, Sequence

import numpy as np

from ..core.cameras import CameraRig
from ..core.fields import encode_uint8, PartFields
from ..core.skeleton import JOINT_NAMES, LIMB_NAMES

FRAME_TOPIC = '/dataset/frame'
ENCODING_FLOAT32 = 0
ENCODING_UINT8 = 1
ENCODINGS = {'float32': ENCODING_FLOAT32, 'uint8': ENCODING_UINT8}
MSGS_PACKAGE = 'mvbayes_msgs'
MSG_NAMES = ('PartFields', 'TrackedSkeleton', 'TrackedSkeletonArray')


def camera_namespace(camera_name: str) -> str:
    """Return the ROS namespace of a camera (same rule as ros.conversions.camera_namespace).

    Repeated here because ros.conversions needs the built mvbayes_msgs package, which the
    converter must not.
    """
    token = re.sub(r'[^A-Za-z0-9_]', '_', str(camera_name).strip())
    if not token:
        raise ValueError('camera name must not be empty')
    return token if token[0].isalpha() else 'cam' + token


def frame_stamp_ns(frame: int, frame_rate: float) -> int:
    """Stamp in nanoseconds of a dataset frame number (frame / frame_rate seconds)."""
    return int(round(frame * 1e9 / frame_rate))


def stamp_to_frame(stamp_s: float, frame_rate: float) -> int:
    """Dataset frame number of a stamp written by this converter."""
    return int(round(stamp_s * frame_rate))


class DatasetSource(Protocol):
    """What the converter needs from a dataset (Shelf, a synthetic Campus scene, ...)."""

    name: str
    rig: CameraRig
    frame_rate: float
    frames: Sequence[int]          # dataset frame numbers, increasing

    def part_fields(self, index: int) -> List[Optional[PartFields]]:
        """Per camera of `rig`, the part fields of frame `frames[index]` (None: no image)."""


def find_msg_dir() -> Path:
    """Locate the `.msg` files of mvbayes_msgs: $MVBAYES_MSGS_DIR, the checkout, or the install."""
    candidates = []
    if os.environ.get('MVBAYES_MSGS_DIR'):
        candidates.append(Path(os.environ['MVBAYES_MSGS_DIR']))
    candidates.append(Path(__file__).resolve().parents[3] / MSGS_PACKAGE / 'msg')
    candidates.append(Path.cwd() / MSGS_PACKAGE / 'msg')
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory(MSGS_PACKAGE)) / 'msg')
    except Exception:  # noqa: B902 - not installed or no ament index: try the others
        pass
    for candidate in candidates:
        if all((candidate / f'{name}.msg').is_file() for name in MSG_NAMES):
            return candidate
    raise ValueError('cannot find the mvbayes_msgs .msg files (looked in '
                     f'{", ".join(str(c) for c in candidates)}); set MVBAYES_MSGS_DIR')


def make_typestore(msg_dir: Optional[Path] = None):
    """Return a rosbags typestore for ROS 2 Jazzy plus the mvbayes_msgs types."""
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = find_msg_dir() if msg_dir is None else Path(msg_dir)
    types = {}
    for name in MSG_NAMES:
        path = msg_dir / f'{name}.msg'
        try:
            types.update(get_types_from_msg(path.read_text(), f'{MSGS_PACKAGE}/msg/{name}'))
        except Exception as err:  # noqa: B902 - rosbags raises its own parse errors
            raise ValueError(f'cannot parse message definition {path}: {err}') from err
    store.register(types)
    return store


class MessageFactory:
    """Builds rosbags message objects of the bag's types."""

    def __init__(self, store):
        self.store = store
        self.types = store.types

    def header(self, stamp_ns: int, frame_id: str):
        """Return a std_msgs/Header."""
        time_type = self.types['builtin_interfaces/msg/Time']
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        stamp = time_type(sec=sec, nanosec=nanosec)
        return self.types['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id)

    def camera_info(self, camera, stamp_ns: int, frame_id: str):
        """Return a sensor_msgs/CameraInfo of a core Camera."""
        roi = self.types['sensor_msgs/msg/RegionOfInterest'](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
        projection = np.hstack([camera.K, np.zeros((3, 1))])
        return self.types['sensor_msgs/msg/CameraInfo'](
            header=self.header(stamp_ns, frame_id), height=int(camera.height),
            width=int(camera.width), distortion_model='plumb_bob',
            d=np.asarray(camera.dist, np.float64), k=camera.K.astype(np.float64).ravel(),
            r=np.eye(3).ravel(), p=projection.astype(np.float64).ravel(), binning_x=0,
            binning_y=0, roi=roi)

    def part_fields(self, fields: PartFields, image_size, stamp_ns: int, frame_id: str,
                    encoding: int = ENCODING_UINT8):
        """Return a mvbayes_msgs/PartFields (same encoding as ros.conversions)."""
        fields.validate()
        if encoding == ENCODING_FLOAT32:
            conf = np.frombuffer(np.ascontiguousarray(fields.conf, '<f4').tobytes(), np.uint8)
            paf = np.frombuffer(np.ascontiguousarray(fields.paf, '<f4').tobytes(), np.uint8)
        elif encoding == ENCODING_UINT8:
            conf, paf = (q.ravel() for q in encode_uint8(fields))
        else:
            raise ValueError(f'unknown encoding {encoding}')
        height, width = fields.conf.shape[1:]
        return self.types['mvbayes_msgs/msg/PartFields'](
            header=self.header(stamp_ns, frame_id), image_width=int(image_size[0]),
            image_height=int(image_size[1]), stride=float(fields.stride), height=int(height),
            width=int(width), joint_names=list(JOINT_NAMES), limb_names=list(LIMB_NAMES),
            encoding=int(encoding), confidence=conf, pafs=paf)


@dataclass
class ConversionStats:
    """What write_bag did."""

    path: Path
    frames: int
    messages: int
    seconds: float
    size_bytes: int


def write_bag(source: DatasetSource, output, encoding: str = 'uint8', compress: bool = True,
              overwrite: bool = False, start: int = 0, count: Optional[int] = None,
              progress: Optional[Callable[[int, int], None]] = None) -> ConversionStats:
    """Write `source` frames [start, start + count) into an MCAP rosbag2 bag at `output`.

    `output` is the bag directory (rosbag2 bags are folders: metadata.yaml + the .mcap file).
    """
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    if encoding not in ENCODINGS:
        raise ValueError(f'encoding must be one of {sorted(ENCODINGS)}, got {encoding!r}')
    output = Path(output)
    if output.exists():
        if not overwrite:
            raise ValueError(f'{output} exists (pass overwrite=True / --overwrite)')
        shutil.rmtree(output) if output.is_dir() else output.unlink()
    frames = list(source.frames)
    stop = len(frames) if count is None else min(len(frames), start + count)
    if not 0 <= start < stop:
        raise ValueError(f'no frames to convert (start {start}, count {count}, '
                         f'{len(frames)} frames)')
    store = make_typestore()
    factory = MessageFactory(store)
    names = [camera_namespace(c.name) for c in source.rig.cameras]
    if len(set(names)) != len(names):
        raise ValueError(f'camera names map to clashing namespaces {names}')
    began = time.perf_counter()
    writer = Writer(output, version=9, storage_plugin=StoragePlugin.MCAP)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    messages = 0
    with writer:
        info_conn = [writer.add_connection(f'/{n}/camera_info', 'sensor_msgs/msg/CameraInfo',
                                           typestore=store) for n in names]
        field_conn = [writer.add_connection(f'/{n}/part_fields', 'mvbayes_msgs/msg/PartFields',
                                            typestore=store) for n in names]
        frame_conn = writer.add_connection(FRAME_TOPIC, 'std_msgs/msg/Header', typestore=store)
        writer.set_custom_data('mvbayes.dataset', source.name)
        writer.set_custom_data('mvbayes.frame_rate', repr(float(source.frame_rate)))
        writer.set_custom_data('mvbayes.first_frame', str(frames[start]))
        writer.set_custom_data('mvbayes.num_frames', str(stop - start))
        writer.set_custom_data('mvbayes.cameras', ','.join(names))
        for key, value in (getattr(source, 'metadata', None) or {}).items():
            writer.set_custom_data(f'mvbayes.{key}', str(value))
        for index in range(start, stop):
            frame = frames[index]
            stamp = frame_stamp_ns(frame, source.frame_rate)
            fields = source.part_fields(index)
            if len(fields) != len(names):
                raise ValueError(f'{source.name} frame {frame}: {len(fields)} cameras of fields, '
                                 f'rig has {len(names)}')
            writer.write(frame_conn, stamp, store.serialize_cdr(
                factory.header(stamp, str(frame)), 'std_msgs/msg/Header'))
            for cam, (camera, ns) in enumerate(zip(source.rig.cameras, names)):
                optical = f'{ns}_optical_frame'
                writer.write(info_conn[cam], stamp, store.serialize_cdr(
                    factory.camera_info(camera, stamp, optical), 'sensor_msgs/msg/CameraInfo'))
                messages += 1
                if fields[cam] is None:
                    continue
                msg = factory.part_fields(fields[cam], (camera.width, camera.height), stamp,
                                          optical, ENCODINGS[encoding])
                writer.write(field_conn[cam], stamp,
                             store.serialize_cdr(msg, 'mvbayes_msgs/msg/PartFields'))
                messages += 1
            messages += 1
            if progress is not None:
                progress(index - start + 1, stop - start)
    size = sum(p.stat().st_size for p in output.rglob('*') if p.is_file())
    return ConversionStats(output, stop - start, messages, time.perf_counter() - began, size)


class DetectionSource:
    """Loaded BODY_25 detections as a DatasetSource: part fields rendered per frame on demand.

    `dataset` is a `data.shelf.ShelfDataset` or a `data.detection_layout` recording.

    `metadata` goes into the bag's custom_data as `mvbayes.<key>`.
    """

    def __init__(self, dataset, name: str = 'detections', stride: float = 8,
                 sigma_px: float = 7.0, half_width_px: Optional[float] = None,
                 paf_power: Optional[float] = None, metadata: Optional[dict] = None,
                 head_map: Optional[str] = None):
        from .head_map import DEFAULT_HEAD_MAP
        self.dataset = dataset
        self.name = name
        self.rig = self.dataset.rig
        self.frame_rate = self.dataset.frame_rate
        self.frames = self.dataset.frames
        self.options = {'stride': stride, 'sigma_px': sigma_px,
                        'half_width_px': half_width_px, 'paf_power': paf_power,
                        'head_map': head_map or DEFAULT_HEAD_MAP}
        # The head map changes the rendered fields: a bag of another one is not reused.
        self.metadata = dict(metadata or {}, head_map=self.options['head_map'])

    def part_fields(self, index: int) -> List[Optional[PartFields]]:
        """Render all cameras of one frame."""
        from .body25 import to_part_fields
        return [to_part_fields(dets, (cam.width, cam.height), **self.options)
                for dets, cam in zip(self.dataset.frame_detections(index), self.rig.cameras)]


class ShelfSource(DetectionSource):
    """The Shelf detections (a folder in the Shelf layout, frames 300..) as a DatasetSource."""

    def __init__(self, root, stride: float = 8, sigma_px: float = 7.0,
                 half_width_px: Optional[float] = None, paf_power: Optional[float] = None,
                 head_map: Optional[str] = None):
        from .shelf import load_shelf
        super().__init__(load_shelf(root), 'shelf', stride, sigma_px, half_width_px, paf_power,
                         head_map=head_map)


def read_bag_metadata(path) -> dict:
    """Return the mvbayes custom_data of a bag written by write_bag ({} for other bags)."""
    import yaml
    path = Path(path)
    meta = path / 'metadata.yaml' if path.is_dir() else path.with_name('metadata.yaml')
    if not meta.is_file():
        return {}
    try:
        info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
    except (OSError, KeyError, TypeError, yaml.YAMLError) as err:
        raise ValueError(f'cannot read bag metadata {meta}: {err}') from err
    data = info.get('custom_data') or {}
    return {k: v for k, v in data.items() if str(k).startswith('mvbayes.')}


class SyntheticSource:
    """A `data.synthetic.SyntheticScene` as a DatasetSource (frames numbered from 0)."""

    def __init__(self, scene, name: str = 'synthetic'):
        self.scene = scene
        self.name = name
        self.rig = scene.rig
        self.frame_rate = float(scene.config.fps)
        self.frames = list(range(len(scene)))

    def part_fields(self, index: int) -> List[Optional[PartFields]]:
        """Split the scene's stacked FrameFields of one frame back into per-camera fields."""
        stacked = self.scene.frame(index).fields
        out = []
        for cam, camera in enumerate(self.rig.cameras):
            if not stacked.present[cam]:
                out.append(None)
                continue
            stride = float(stacked.stride[cam])
            rows = int(np.ceil(camera.height / stride))
            cols = int(np.ceil(camera.width / stride))
            out.append(PartFields(np.ascontiguousarray(stacked.conf[cam, :, :rows, :cols]),
                                  np.ascontiguousarray(stacked.paf[cam, :, :, :rows, :cols]),
                                  stride))
        return out
