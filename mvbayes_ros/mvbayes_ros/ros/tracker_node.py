"""The multi-camera 3D pose tracker node ('mvbayes_tracker', executable 'tracker').

Subscribes ``<ns>/part_fields`` (mvbayes_msgs/PartFields) and ``<ns>/camera_info``
(sensor_msgs/CameraInfo) of every camera (with ``input_mode: images``: ``<ns>/image_raw``
(sensor_msgs/Image) instead of part fields, which the 2D network of vision.part_network turns
into part fields, all cameras of a frame in one call), synchronises the cameras by header
stamp, runs the ROS-free core tracker on each synchronised frame and publishes
``/mvbayes/skeletons`` (mvbayes_msgs/TrackedSkeletonArray, stamp of the camera frames,
frame_id world_frame), ``/mvbayes/markers`` (visualization_msgs/MarkerArray) and
``/diagnostics``.

Extrinsics and intrinsics come from the calibration file; camera_info is checked against it.
Everything runs in one single-threaded executor, so processing is deterministic: a frame is
tracked in the callback whose message completes it (or in the synchroniser's timer).
"""
import sys
import time
from typing import Dict, List, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from mvbayes_msgs.msg import PartFields as PartFieldsMsg
from mvbayes_msgs.msg import TrackedSkeleton, TrackedSkeletonArray
from rclpy.exceptions import InvalidTopicNameException, ParameterException
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from .conversions import (check_camera_info, InvalidMessage, part_fields_from_msg,
                          skeleton_array_msg, stamp_to_ns)
from .diagnostics import TrackerDiagnostics
from .markers import SkeletonMarkers
from .node_common import (input_qos, load_part_network, resolve_calibration_path,  # noqa: F401
                          spin_node, StartupError, ThrottledWarnings)
from .parameters import build_params, camera_namespaces, declare_parameters
from .sync import ClockOffsetMonitor, StampSynchronizer
from ..core.build import build_tracker
from ..core.cameras import CameraRig, load_calibration
from ..core.fields import FrameFields

NODE_NAME = 'mvbayes_tracker'
SKELETONS_TOPIC = '/mvbayes/skeletons'
MARKERS_TOPIC = '/mvbayes/markers'
DIAGNOSTICS_TOPIC = '/diagnostics'


def select_cameras(rig: CameraRig, names: List[str]) -> CameraRig:
    """Sub-rig with the named cameras in the given order."""
    missing = [n for n in names if n not in rig.names]
    if missing:
        raise StartupError(f'cameras {missing} are not in the calibration file '
                           f'(it has {rig.names})')
    return CameraRig([rig.cameras[rig.names.index(n)] for n in names])


class TrackerNode(Node):
    """ROS 2 front end of the core tracker; see the module docstring."""

    def __init__(self, **kwargs):
        """Declare and validate parameters, load calibration and models, wire the topics."""
        super().__init__(NODE_NAME, **kwargs)
        try:
            self.values = declare_parameters(self)
        except (ValueError, ParameterException) as err:
            raise StartupError(f'invalid parameters: {err}') from err
        values = self.values
        self.camera_names = [str(c) for c in values['cameras']]
        self.namespaces = camera_namespaces(values)
        self.world_frame = values['world_frame']
        self.confidence_threshold = values['confidence_threshold']
        self.rig = self._load_rig(values)
        self.part_network = self._load_part_network(values)
        self._check_device(values)
        self.tracker = self._build_tracker(values)

        self.sync = StampSynchronizer(
            self.camera_names, slop=values['sync_slop'], queue_depth=values['sync_queue_depth'],
            max_delay=values['sync_max_delay'], camera_timeout=values['sync_camera_timeout'],
            jump_threshold=values['sync_jump_threshold'],
            assume_ordered=values['sync_assume_ordered'])
        self.clock_offsets = ClockOffsetMonitor(self.camera_names,
                                                values['clock_offset_tolerance'])
        self.diagnostics = TrackerDiagnostics(self.camera_names, node_name=NODE_NAME)
        self.markers = SkeletonMarkers(self.confidence_threshold,
                                       lifetime=values['marker_lifetime'],
                                       labels=values['marker_labels'])
        self.warnings = ThrottledWarnings(self.get_logger(), values['warning_throttle_period'])
        self._camera_info_checked: Dict[str, Tuple] = {}

        self.skeleton_pub = self.create_publisher(TrackedSkeletonArray, SKELETONS_TOPIC, 10)
        self.marker_pub = (self.create_publisher(MarkerArray, MARKERS_TOPIC, 10)
                           if values['publish_markers'] else None)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        qos = input_qos(values['qos_reliability'], values['qos_depth'])
        self._inputs = []
        try:
            for camera, namespace in zip(self.camera_names, self.namespaces):
                base = '/' + namespace.strip('/')
                if self.part_network is not None:  # input_mode images
                    self._inputs.append(self.create_subscription(
                        Image, f'{base}/image_raw',
                        lambda msg, camera=camera: self._on_image(camera, msg), qos))
                else:
                    self._inputs.append(self.create_subscription(
                        PartFieldsMsg, f'{base}/part_fields',
                        lambda msg, camera=camera: self._on_part_fields(camera, msg), qos))
                self._inputs.append(self.create_subscription(
                    CameraInfo, f'{base}/camera_info',
                    lambda msg, camera=camera: self._on_camera_info(camera, msg), qos))
        except InvalidTopicNameException as err:
            raise StartupError(f'invalid camera namespace: {err}') from err
        # Partial frames become due without any message arriving: poll the synchroniser.
        poll_period = min(0.05, max(0.005, values['sync_max_delay'] / 4.0))
        self.create_timer(poll_period, self._on_poll_timer)
        self.create_timer(values['diagnostics_period'], self._publish_diagnostics)
        self.get_logger().info(
            f'tracking {len(self.camera_names)} cameras '
            f'({", ".join(f"{c} on /{n}" for c, n in zip(self.camera_names, self.namespaces))})'
            f' in frame {self.world_frame!r}; publishing {SKELETONS_TOPIC}')

    # -- startup ------------------------------------------------------------------------------

    def _load_rig(self, values) -> CameraRig:
        size = values.get('calibration_image_size') or None
        path = resolve_calibration_path(values['calibration_file'])
        try:
            rig = load_calibration(path, image_size=tuple(size) if size else None)
        except (OSError, ValueError) as err:
            raise StartupError(f'cannot load calibration_file: {err}') from err
        return select_cameras(rig, self.camera_names)

    @staticmethod
    def _load_part_network(values):
        """Return the 2D network of input_mode 'images' (vision.part_network), else None."""
        if values['input_mode'] != 'images':
            return None
        return load_part_network(values['part_network_model_path'], values['device'],
                                 values['num_threads'], "input_mode 'images'")

    @staticmethod
    def _check_device(values):
        import torch
        if values['device'].startswith('cuda') and not torch.cuda.is_available():
            raise StartupError(f"device {values['device']!r} requested but CUDA is not "
                               'available')

    def _build_tracker(self, values):
        try:
            return build_tracker(self.rig, build_params(values))
        except (OSError, ValueError, RuntimeError) as err:
            raise StartupError(f'cannot build the tracker: {err}') from err

    # -- inputs -------------------------------------------------------------------------------

    def _reject(self, camera, reason: str, message: str, now: float):
        self.diagnostics.record_rejected(camera, reason)
        self.warnings.warn((camera, reason), message, now)

    def _on_part_fields(self, camera: str, msg):
        now = time.monotonic()
        self.diagnostics.record_input(camera, now)
        index = self.camera_names.index(camera)
        try:  # geometry checked against the calibration, stated image size or not
            fields = part_fields_from_msg(msg, tuple(self.rig.image_sizes[index]))
        except InvalidMessage as err:
            self._reject(camera, err.reason, f'camera {camera}: part fields rejected: {err}', now)
            return
        self._check_clock_offset(camera, msg, now)
        groups = self.sync.add(camera, stamp_to_ns(msg.header.stamp),
                               (fields, msg.header.stamp, now), now)
        self._handle(groups)

    def _on_image(self, camera: str, msg):
        from ..vision.images import decode_image, ImageError
        now = time.monotonic()
        self.diagnostics.record_input(camera, now)
        index = self.camera_names.index(camera)
        try:
            image = decode_image(msg, self.part_network.spec.channel_order,
                                 tuple(int(v) for v in self.rig.image_sizes[index]))
        except ImageError as err:
            self._reject(camera, err.reason, f'camera {camera}: image rejected: {err}', now)
            return
        self._check_clock_offset(camera, msg, now)
        groups = self.sync.add(camera, stamp_to_ns(msg.header.stamp),
                               (image, msg.header.stamp, now), now)
        self._handle(groups)

    def _check_clock_offset(self, camera: str, msg, now: float):
        event = self.clock_offsets.observe(camera, stamp_to_ns(msg.header.stamp), now)
        if event is not None and event.kind == 'clock_offset':
            self.get_logger().warning(event.detail)
        elif event is not None:
            self.get_logger().info(event.detail)

    def _on_camera_info(self, camera: str, msg):
        now = time.monotonic()
        key = (tuple(msg.k), int(msg.width), int(msg.height))
        if self._camera_info_checked.get(camera) == key:
            return  # same as last time: already checked (and warned about)
        self._camera_info_checked[camera] = key
        calibrated = self.rig.cameras[self.camera_names.index(camera)]
        try:
            warning = check_camera_info(msg, calibrated)
        except InvalidMessage as err:
            self._reject(camera, err.reason, f'camera {camera}: camera_info rejected: {err}',
                         now)
            return
        if warning:
            self.diagnostics.record_rejected(camera, 'camera_info_mismatch')
            self.warnings.warn((camera, 'camera_info_mismatch'), warning, now)

    def _on_poll_timer(self):
        self._handle(self.sync.poll(time.monotonic()))

    # -- tracking -----------------------------------------------------------------------------

    def _handle_sync_events(self):
        for event in self.sync.drain_events():
            if event.kind == 'time_jump':
                self.get_logger().warning(event.detail + '; tracks reset')
                self.tracker.reset()
            elif event.kind == 'camera_dead':
                self.get_logger().warning(event.detail)
            else:
                self.get_logger().info(event.detail)

    def _handle(self, groups):
        self._handle_sync_events()
        for group in groups:
            self._track(group)

    def _track(self, group):
        fields = [group.messages[c][0] if c in group.messages else None
                  for c in self.camera_names]
        anchor = next(c for c in self.camera_names
                      if c in group.messages and group.stamps_ns[c] == group.stamp_ns)
        stamp = group.messages[anchor][1]
        first_arrival = min(m[2] for m in group.messages.values())
        try:
            if self.part_network is not None:  # images -> part fields, one batched call
                fields = self.part_network.fields_or_none(fields)
            estimates = self.tracker.step(FrameFields.stack(fields, stamp=group.stamp))
        except Exception as err:  # noqa: B902 - a bad frame must not stop the node
            self.diagnostics.record_failed_frame()
            self.warnings.warn(('tracker', type(err).__name__),
                               f'tracker failed on frame {group.stamp:.3f}: {err!r}',
                               time.monotonic())
            return
        for index, (reason, detail) in self.tracker.rejected_cameras.items():
            camera = self.camera_names[index]
            self._reject(camera, reason, f'camera {camera}: part fields ignored for frame '
                         f'{group.stamp:.3f}: {detail}', time.monotonic())
        header = Header(stamp=stamp, frame_id=self.world_frame)
        message = skeleton_array_msg(estimates, header, self.confidence_threshold)
        self.skeleton_pub.publish(message)
        if self.marker_pub is not None:
            self.marker_pub.publish(
                self.markers.build(estimates, header, self.tracker.ended_track_ids))
        now = time.monotonic()
        confirmed = sum(1 for s in message.skeletons if s.state != TrackedSkeleton.TENTATIVE)
        self.diagnostics.record_frame(now, now - first_arrival, len(estimates), confirmed,
                                      group.missing)

    def _publish_diagnostics(self):
        self.diagnostics.set_sync_state(self.sync.stats.dropped, self.sync.dead_cameras)
        stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(self.diagnostics.build(stamp, time.monotonic()))


def main(args=None):
    """Run the tracker node until Ctrl-C; exit code 1 on a startup error."""
    return spin_node(TrackerNode, NODE_NAME, args)


if __name__ == '__main__':
    sys.exit(main())
