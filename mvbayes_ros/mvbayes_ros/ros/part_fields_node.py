# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The 2D part-field producer node ('mvbayes_part_fields', executable 'part_fields').

Subscribes ``<ns>/image_raw`` (sensor_msgs/Image) of one or more cameras, runs the 2D network
of vision.part_network on them (the same code as the tracker's ``input_mode: images``: images
decoded by vision.images, the pending images of all cameras in one batched call) and publishes
``<ns>/part_fields`` (mvbayes_msgs/PartFields, header of the image), which the tracker consumes
in its default ``input_mode: part_fields``. Run one per camera, per GPU or per machine.
Topic names resolve in the node's namespace (a camera namespace starting with '/' stays
absolute), like the tracker's.

Wire encoding (parameters ``encoding`` and ``field_downsample``): float32 (4 bytes a value),
uint8 (1 byte a value, the message's ENCODING_UINT8) and, for either, the fields at an integer
multiple of the network stride (``field_downsample`` 2: a quarter of the cells; each kept cell
takes the strongest value around it, so peaks and limb bands are not stepped over).
tools/part_fields_bandwidth measures the bytes and the accuracy cost of each on Shelf.

Per camera at most ``queue_depth`` images wait for the network; beyond that the oldest is
dropped and counted (``dropped_overflow`` on /diagnostics), so a producer slower than its
cameras keeps its latency bounded. Images whose batch waits up to ``batch_wait`` seconds for
the other cameras' image of the same stamp, so a multi-camera producer runs one call a frame.
"""
from collections import Counter, deque
import sys
import time
from typing import Dict, List, Optional

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from mvbayes_msgs.msg import PartFields as PartFieldsMsg
import numpy as np
from rcl_interfaces.msg import ParameterType
from rclpy.exceptions import (InvalidTopicNameException, ParameterException,
                              ParameterUninitializedException)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

from .conversions import part_fields_to_msg, stamp_to_ns
from .node_common import (camera_namespaces, FRONT_ENDS, input_qos, load_part_network,
                          ParameterSpec, reject_unknown_overrides, spin_node, StartupError,
                          ThrottledWarnings)
from ..core.fields import PartFields

NODE_NAME = 'mvbayes_part_fields'
DIAGNOSTICS_TOPIC = '/diagnostics'
ENCODINGS = {'float32': PartFieldsMsg.ENCODING_FLOAT32, 'uint8': PartFieldsMsg.ENCODING_UINT8}

P = ParameterType
PARAMETERS = (
    ParameterSpec('cameras', P.PARAMETER_STRING_ARRAY, None,
                  'Camera names (as in the calibration file) whose images this node turns '
                  'into part fields.', required=True),
    ParameterSpec('camera_namespaces', P.PARAMETER_STRING_ARRAY, None,
                  'Topic namespace per camera; unset: derived from the camera name ("0" -> '
                  '"cam0"). Input <namespace>/image_raw, output <namespace>/part_fields.'),
    ParameterSpec('part_network', P.PARAMETER_STRING, 'openpose',
                  '2D front end: openpose (part-field network) or movenet (MoveNet MultiPose '
                  'keypoints rendered into part fields; faster).', choices=FRONT_ENDS),
    ParameterSpec('part_network_model_path', P.PARAMETER_STRING, '',
                  '2D network (ONNX); empty: the one of part_network that scripts/setup.sh '
                  'fetches and converts.'),
    ParameterSpec('input_width', P.PARAMETER_INTEGER, 0,
                  'Network input width in pixels (images are scaled to it; larger: finer '
                  'fields, slower); for movenet the long side, rounded up to a multiple of '
                  "32. 0: the network's default (openpose 432, movenet 256).",
                  value_range=(0, 8192)),
    ParameterSpec('device', P.PARAMETER_STRING, 'cpu', 'cpu or cuda[:index].'),
    ParameterSpec('num_threads', P.PARAMETER_INTEGER, 0,
                  'onnxruntime intra-op threads (0: its default).', value_range=(0, 256)),
    ParameterSpec('encoding', P.PARAMETER_STRING, 'uint8', 'Value encoding on the wire.',
                  choices=tuple(ENCODINGS)),
    ParameterSpec('field_downsample', P.PARAMETER_INTEGER, 1,
                  'Publish the fields at this multiple of the network stride (1: as the '
                  'network gives them; 2: a quarter of the bytes).', value_range=(1, 8)),
    ParameterSpec('queue_depth', P.PARAMETER_INTEGER, 2,
                  'Images per camera waiting for the network; the oldest is dropped beyond.',
                  value_range=(1, 100)),
    ParameterSpec('batch_wait', P.PARAMETER_DOUBLE, 0.01,
                  'Longest wait (s) for the other cameras of a frame before running the '
                  'network on the images that are there.', value_range=(0.0, 1.0)),
    ParameterSpec('input_reliability', P.PARAMETER_STRING, 'best_effort',
                  'Reliability of the image subscriptions.', choices=('best_effort', 'reliable')),
    ParameterSpec('input_depth', P.PARAMETER_INTEGER, 5, 'History depth of the image '
                  'subscriptions.', value_range=(1, 1000)),
    ParameterSpec('output_reliability', P.PARAMETER_STRING, 'reliable',
                  'Reliability of the part_fields publishers (a best-effort tracker matches '
                  'either).', choices=('best_effort', 'reliable')),
    ParameterSpec('output_depth', P.PARAMETER_INTEGER, 2, 'History depth of the part_fields '
                  'publishers.', value_range=(1, 1000)),
    ParameterSpec('diagnostics_period', P.PARAMETER_DOUBLE, 1.0,
                  'Seconds between /diagnostics messages.', value_range=(0.1, 60.0)),
    ParameterSpec('warning_throttle_period', P.PARAMETER_DOUBLE, 5.0,
                  'Seconds between repeated warnings about the same input problem.',
                  value_range=(0.1, 3600.0)),
)


# -- encoding (ROS-free but for the message) --------------------------------------------------

def _pool_subsample(values: np.ndarray, key: np.ndarray, factor: int) -> np.ndarray:
    """Every factor-th cell of values (..., H, W), each the value of largest key around it.

    Cell (r, c) of the result is centred on cell (f r, f c) of the input (the same image
    pixel, so pixel = cell x stride holds at stride f x s) and takes the input value whose key
    is largest within +-(f // 2) cells: peak heights and limb bands survive the coarser grid,
    which plain subsampling would step over.
    """
    radius = int(factor) // 2
    height, width = values.shape[-2:]
    pad = [(0, 0)] * (values.ndim - 2) + [(radius, radius)] * 2
    values_p = np.pad(values, pad, mode='edge')
    key_p = np.pad(key, [(0, 0)] * (key.ndim - 2) + [(radius, radius)] * 2, mode='edge')
    best_value = best_key = None
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            rows = slice(radius + dy, radius + dy + height, factor)
            cols = slice(radius + dx, radius + dx + width, factor)
            value, k = values_p[..., rows, cols], key_p[..., rows, cols]
            if best_value is None:
                best_value, best_key = value.copy(), k.copy()
                continue
            better = k > best_key
            best_key = np.where(better, k, best_key)
            best_value = np.where(better, value, best_value)
    return np.ascontiguousarray(best_value, np.float32)


def downsample_fields(fields: PartFields, factor: int) -> PartFields:
    """Part fields at factor x their stride (factor 1: unchanged); see _pool_subsample."""
    factor = int(factor)
    if factor < 1:
        raise ValueError(f'field_downsample must be >= 1, got {factor}')
    if factor == 1:
        return fields
    conf = _pool_subsample(fields.conf, fields.conf, factor)
    norm = np.sqrt(fields.paf[:, 0] ** 2 + fields.paf[:, 1] ** 2)[:, None]
    paf = _pool_subsample(fields.paf, norm, factor)
    return PartFields(conf, paf, float(fields.stride) * factor)


def encode_fields(fields: PartFields, image_size, header=None, encoding: str = 'uint8',
                  downsample: int = 1) -> PartFieldsMsg:
    """Core PartFields -> the PartFields message as this node publishes it."""
    if encoding not in ENCODINGS:
        raise ValueError(f'encoding must be one of {sorted(ENCODINGS)}, got {encoding!r}')
    return part_fields_to_msg(downsample_fields(fields, downsample), image_size, header,
                              ENCODINGS[encoding])


def message_bytes(msg: PartFieldsMsg) -> int:
    """Payload bytes of a PartFields message (fields, names and header; CDR framing aside)."""
    names = sum(len(n) + 5 for n in list(msg.joint_names) + list(msg.limb_names))
    return (len(msg.confidence) + len(msg.pafs) + names + len(msg.header.frame_id) + 5
            + 8 + 4 * 5 + 1 + 8)


# -- node -------------------------------------------------------------------------------------

class _Pending:
    __slots__ = ('stamp_ns', 'arrival', 'header', 'image')

    def __init__(self, stamp_ns, arrival, header, image):
        self.stamp_ns, self.arrival, self.header, self.image = stamp_ns, arrival, header, image


def declare(node) -> Dict[str, object]:
    """Declare the node's parameters; return name -> value (ValueError when invalid)."""
    reject_unknown_overrides(node, [spec.name for spec in PARAMETERS])
    values = {}
    for spec in PARAMETERS:
        default = spec.default if spec.default is not None else Parameter.Type(spec.ros_type)
        node.declare_parameter(spec.name, default, spec.descriptor())
        try:
            value = node.get_parameter(spec.name).value
        except ParameterUninitializedException:
            value = None
        if hasattr(value, 'tolist'):
            value = value.tolist()
        values[spec.name] = list(value) if isinstance(value, (list, tuple)) else value
        if spec.required and values[spec.name] in (None, '', []):
            raise ValueError(f'parameter {spec.name} is required: {spec.description}')
        if spec.choices and values[spec.name] not in spec.choices:
            raise ValueError(f'parameter {spec.name} must be one of {spec.choices}, got '
                             f'{values[spec.name]!r}')
    names = [str(c) for c in values['cameras']]
    if len(set(names)) != len(names):
        raise ValueError(f'parameter cameras has repeated names: {names}')
    return values


class PartFieldsNode(Node):
    """Images -> part fields for the tracker; see the module docstring."""

    def __init__(self, **kwargs):
        """Declare parameters, load the network, wire the topics."""
        super().__init__(NODE_NAME, **kwargs)
        try:
            values = declare(self)
            self.namespaces = camera_namespaces(values)
        except (ValueError, ParameterException) as err:
            raise StartupError(f'invalid parameters: {err}') from err
        self.values = values
        # Diagnostics names follow the node's real name (namespace included, as renamed).
        self.diagnostics_name = self.get_fully_qualified_name().lstrip('/')
        self.cameras = [str(c) for c in values['cameras']]
        path = values['part_network_model_path']
        if not path and values['part_network'] == 'openpose':
            from ..vision.model_store import default_model_path
            path = str(default_model_path())
        self.network = load_part_network(path, values['device'], values['num_threads'],
                                         'the part_fields node', values['input_width'],
                                         values['part_network'])
        self.encoding = values['encoding']
        self.downsample = int(values['field_downsample'])
        self.queue_depth = int(values['queue_depth'])
        self.batch_wait = float(values['batch_wait'])
        self.warnings = ThrottledWarnings(self.get_logger(), values['warning_throttle_period'])
        self._queues = {c: deque() for c in self.cameras}
        self.received = Counter()
        self.published = Counter()
        self.dropped = Counter()          # (camera, reason) -> messages
        self.bytes_sent = Counter()
        self._network_ms: deque = deque(maxlen=100)
        self._latency_ms: deque = deque(maxlen=100)
        out_qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=values['output_depth'],
                             reliability=(ReliabilityPolicy.RELIABLE
                                          if values['output_reliability'] == 'reliable'
                                          else ReliabilityPolicy.BEST_EFFORT))
        in_qos = input_qos(values['input_reliability'], values['input_depth'])
        self._field_pubs = {}
        try:
            for camera, namespace in zip(self.cameras, self.namespaces):
                base = namespace.rstrip('/')  # relative unless it starts with '/'
                self._field_pubs[camera] = self.create_publisher(
                    PartFieldsMsg, f'{base}/part_fields', out_qos)
                self.create_subscription(Image, f'{base}/image_raw',
                                         lambda msg, c=camera: self._on_image(c, msg), in_qos)
        except InvalidTopicNameException as err:
            raise StartupError(f'invalid camera namespace: {err}') from err
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        # Armed only while a partial batch waits: always running (every 5 ms at the default
        # batch_wait) it kept an idle node at 17% of a core, the core the tracker needs.
        self._batch_timer = self.create_timer(
            max(0.002, min(0.02, self.batch_wait / 2 or 0.005)), self._on_timer)
        self._batch_timer.cancel()
        self.create_timer(values['diagnostics_period'], self._publish_diagnostics)
        down = f', {self.downsample}x stride' if self.downsample > 1 else ''
        self.get_logger().info(
            f'part fields of {len(self.cameras)} cameras '
            f'({", ".join(f"{n}/image_raw" for n in self.namespaces)}) with '
            f'{self.network.model_path.name} on {self.network.providers[0]}; publishing '
            f'<ns>/part_fields ({self.encoding}{down})')

    # -- input ----------------------------------------------------------------------------

    def _on_image(self, camera: str, msg):
        from ..vision.images import decode_image, ImageError
        now = time.monotonic()
        self.received[camera] += 1
        try:
            image = decode_image(msg, self.network.spec.channel_order)
        except ImageError as err:
            self.dropped[(camera, f'rejected_{err.reason}')] += 1
            self.warnings.warn((camera, err.reason), f'camera {camera}: image rejected: {err}',
                               now)
            return
        queue = self._queues[camera]
        queue.append(_Pending(stamp_to_ns(msg.header.stamp), now, msg.header, image))
        while len(queue) > self.queue_depth:
            queue.popleft()
            self.dropped[(camera, 'overflow')] += 1
            self.warnings.warn((camera, 'overflow'),
                               f'camera {camera}: the network is slower than the images; '
                               f'dropping the oldest (queue_depth {self.queue_depth})', now)
        self._process(now)

    def _on_timer(self):
        self._process(time.monotonic())

    def _ready(self, now: float) -> bool:
        heads = [q[0] for q in self._queues.values() if q]
        if not heads:
            return False
        if len(heads) == len(self._queues):
            return True
        return now - min(h.arrival for h in heads) >= self.batch_wait

    def _process(self, now: float):
        """Run the network on the oldest pending image of every camera, when a batch is due."""
        while self._ready(now):
            batch: List[Optional[_Pending]] = [q.popleft() if q else None
                                               for q in self._queues.values()]
            self._run_batch(batch)
            now = time.monotonic()
        waiting = any(self._queues.values())
        if waiting and self._batch_timer.is_canceled():
            self._batch_timer.reset()
        elif not waiting and not self._batch_timer.is_canceled():
            self._batch_timer.cancel()

    def _run_batch(self, batch: List[Optional[_Pending]]):
        start = time.perf_counter()
        try:
            fields = self.network.fields_or_none(
                [None if p is None else p.image for p in batch])
        except Exception as err:  # noqa: B902 - a bad batch must not stop the node
            for camera, pending in zip(self.cameras, batch):
                if pending is not None:
                    self.dropped[(camera, 'network_failed')] += 1
            self.warnings.warn(('network', type(err).__name__),
                               f'part network failed: {err!r}', time.monotonic())
            return
        self._network_ms.append(1e3 * (time.perf_counter() - start))
        for camera, pending, result in zip(self.cameras, batch, fields):
            if pending is None or result is None:
                continue
            height, width = pending.image.shape[:2]
            msg = encode_fields(result, (width, height), pending.header, self.encoding,
                                self.downsample)
            self._field_pubs[camera].publish(msg)
            self.published[camera] += 1
            self.bytes_sent[camera] += message_bytes(msg)
            self._latency_ms.append(1e3 * (time.monotonic() - pending.arrival))

    # -- diagnostics ------------------------------------------------------------------------

    def _publish_diagnostics(self):
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        for camera in self.cameras:
            status = DiagnosticStatus(name=f'{self.diagnostics_name}: camera {camera}',
                                      hardware_id=str(camera))
            drops = {reason: n for (c, reason), n in self.dropped.items() if c == camera}
            status.level = DiagnosticStatus.WARN if drops else DiagnosticStatus.OK
            status.message = (f'{self.published[camera]} published, '
                              f'{sum(drops.values())} dropped')
            mean_bytes = self.bytes_sent[camera] / max(1, self.published[camera])
            status.values = [
                KeyValue(key='received', value=str(self.received[camera])),
                KeyValue(key='published', value=str(self.published[camera])),
                KeyValue(key='bytes_per_message', value=f'{mean_bytes:.0f}'),
                KeyValue(key='encoding', value=self.encoding),
                KeyValue(key='field_downsample', value=str(self.downsample)),
            ] + [KeyValue(key=f'dropped_{reason}', value=str(n))
                 for reason, n in sorted(drops.items())]
            array.status.append(status)
        network = DiagnosticStatus(name=f'{self.diagnostics_name}: network',
                                   hardware_id=self.diagnostics_name,
                                   level=DiagnosticStatus.OK)
        times = list(self._network_ms)
        latencies = list(self._latency_ms)
        network.message = f'{self.network.providers[0]}'
        network.values = [
            KeyValue(key='network_ms_mean', value=f'{np.mean(times) if times else 0.0:.1f}'),
            KeyValue(key='latency_ms_mean',
                     value=f'{np.mean(latencies) if latencies else 0.0:.1f}'),
        ]
        array.status.append(network)
        self.diagnostics_pub.publish(array)


def main(args=None):
    """Run the part_fields node until Ctrl-C; exit code 1 on a startup error."""
    return spin_node(PartFieldsNode, NODE_NAME, args)


if __name__ == '__main__':
    sys.exit(main())
