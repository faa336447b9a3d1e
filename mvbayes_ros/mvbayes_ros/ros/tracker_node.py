# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The multi-camera 3D pose tracker node ('mvbayes_tracker', executable 'tracker').

Subscribes ``<ns>/part_fields`` (mvbayes_msgs/PartFields) and ``<ns>/camera_info``
(sensor_msgs/CameraInfo) of every camera (with ``input_mode: images``: ``<ns>/image_raw``
(sensor_msgs/Image) instead of part fields, which the 2D network of vision.part_network turns
into part fields, all cameras of a frame in one call), synchronises the cameras by header
stamp, runs the ROS-free core tracker on each synchronised frame and publishes
``skeletons`` (mvbayes_msgs/TrackedSkeletonArray, stamp of the camera frames, frame_id
world_frame), ``markers`` (visualization_msgs/MarkerArray), ``/diagnostics`` and the cameras'
poses on ``/tf_static`` (ros.tf_static).

Topic names are relative: they resolve in the node's namespace (``-r __ns:=/robot1`` gives
/robot1/skeletons and /robot1/cam0/part_fields), so trackers run side by side; a camera
namespace starting with '/' stays absolute. /diagnostics and /tf_static are absolute by
convention.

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
from .conversions import FrameInterval
from .diagnostics import TrackerDiagnostics
from .live_parameters import LiveParameters
from .markers import SkeletonMarkers
from .node_common import (input_qos, load_part_network, resolve_calibration_path,  # noqa: F401
                          spin_node, StartupError, ThrottledWarnings)
from .parameters import all_parameter_specs, build_params, camera_namespaces, declare_parameters
from .poll_timer import AdaptivePoll
from .stage_log import StageLog
from .sync import ClockOffsetMonitor, StampSynchronizer
from .tf_static import camera_frame_names, publish_static_transforms, static_transforms
from ..core.build import build_tracker
from ..core.cameras import CameraRig, load_calibration
from ..core.fields import FrameFields

NODE_NAME = 'mvbayes_tracker'
SKELETONS_TOPIC = 'skeletons'
MARKERS_TOPIC = 'markers'
DIAGNOSTICS_TOPIC = '/diagnostics'
# Synchroniser poll while no message waits (ros.poll_timer). Well below the listening
# clock's max_service_gap (>= 0.25 s): longer idle gaps would count as the node being busy.
IDLE_POLL_PERIOD_S = 0.1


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
        self.tf_publisher = self._publish_tf(values)
        self.part_network = self._load_part_network(values)
        self._check_device(values)
        self.tracker = self._build_tracker(values)

        # Partial frames become due without any message arriving: poll the synchroniser.
        poll_period = min(0.05, max(0.005, values['sync_max_delay'] / 4.0))
        self.sync = StampSynchronizer(
            self.camera_names, slop=values['sync_slop'], queue_depth=values['sync_queue_depth'],
            max_delay=values['sync_max_delay'], camera_timeout=values['sync_camera_timeout'],
            jump_threshold=values['sync_jump_threshold'],
            assume_ordered=values['sync_assume_ordered'],
            # Longer between two callbacks: the executor was busy with a frame, not deaf.
            max_service_gap=max(0.25, 5.0 * poll_period))
        self.clock_offsets = ClockOffsetMonitor(self.camera_names,
                                                values['clock_offset_tolerance'],
                                                jump_threshold=values['sync_jump_threshold'])
        # Diagnostics names follow the node's real name (namespace included, as renamed).
        self.diagnostics = TrackerDiagnostics(
            self.camera_names, node_name=self.get_fully_qualified_name().lstrip('/'),
            silence_timeout=values['sync_camera_timeout'],
            jump_threshold=values['sync_jump_threshold'])
        self.markers = SkeletonMarkers(self.confidence_threshold,
                                       lifetime=values['marker_lifetime'],
                                       labels=values['marker_labels'])
        self.warnings = ThrottledWarnings(self.get_logger(), values['warning_throttle_period'])
        self._camera_info_checked: Dict[str, Tuple] = {}
        self.frame_interval = FrameInterval()  # for the skeletons' velocity in m/s
        self._ended_by_reset = []
        self.stage_log = StageLog(values['stage_timing_file']) \
            if values['stage_timing_file'] else None

        self.skeleton_pub = self.create_publisher(TrackedSkeletonArray, SKELETONS_TOPIC, 10)
        self.marker_pub = (self.create_publisher(MarkerArray, MARKERS_TOPIC, 10)
                           if values['publish_markers'] else None)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        qos = input_qos(values['qos_reliability'], values['qos_depth'])
        self._inputs = []
        try:
            for camera, namespace in zip(self.camera_names, self.namespaces):
                base = namespace.rstrip('/')  # relative unless it starts with '/'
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
        # Fast while messages wait for their frame; slow for the time-driven events otherwise.
        self.sync_poll = AdaptivePoll(
            self, self._on_poll_timer, poll_period,
            min(IDLE_POLL_PERIOD_S, values['sync_camera_timeout'] / 4.0))
        self.diagnostics_timer = self.create_timer(values['diagnostics_period'],
                                                   self._publish_diagnostics)
        self.live_parameters = LiveParameters(
            self, [spec.name for spec in all_parameter_specs() if spec.dynamic])
        inputs = ', '.join(f'{c} on {s.topic_name}' for c, s in
                           zip(self.camera_names, self._inputs[::2]))
        self.get_logger().info(
            f'tracking {len(self.camera_names)} cameras ({inputs}) in frame '
            f'{self.world_frame!r}; publishing {self.skeleton_pub.topic_name}')

    # -- startup ------------------------------------------------------------------------------

    def _load_rig(self, values) -> CameraRig:
        size = values.get('calibration_image_size') or None
        path = resolve_calibration_path(values['calibration_file'])
        try:
            rig = load_calibration(path, image_size=tuple(size) if size else None)
        except (OSError, ValueError) as err:
            raise StartupError(f'cannot load calibration_file: {err}') from err
        return select_cameras(rig, self.camera_names)

    def _publish_tf(self, values):
        if not values['publish_tf']:
            return None
        frames = camera_frame_names(values, self.namespaces)
        transforms = static_transforms(self.rig, self.world_frame, frames,
                                       self.get_clock().now().to_msg(),
                                       values['world_parent_frame'], values['world_pose'])
        return publish_static_transforms(self, transforms)

    @staticmethod
    def _load_part_network(values):
        """Return the 2D network of input_mode 'images' (vision.part_network), else None."""
        if values['input_mode'] != 'images':
            return None
        return load_part_network(values['part_network_model_path'], values['device'],
                                 values['num_threads'], "input_mode 'images'",
                                 values['part_network_input_width'], values['part_network'])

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

    def _reject(self, camera, reason: str, message: str, now: float, counts_input=True):
        self.diagnostics.record_rejected(camera, reason, now, counts_input=counts_input)
        self.warnings.warn((camera, reason), message, now)

    def _on_part_fields(self, camera: str, msg):
        now = time.monotonic()
        self.diagnostics.record_input(camera, now, stamp_to_ns(msg.header.stamp))
        index = self.camera_names.index(camera)
        try:  # geometry checked against the calibration, stated image size or not
            fields = part_fields_from_msg(msg, tuple(self.rig.image_sizes[index]))
        except InvalidMessage as err:
            self._reject(camera, err.reason, f'camera {camera}: part fields rejected: {err}', now)
            return
        self._check_clock_offset(camera, msg, now)
        groups = self.sync.add(camera, stamp_to_ns(msg.header.stamp),
                               (fields, msg.header.stamp, now, time.monotonic() - now), now)
        self._handle(groups)

    def _on_image(self, camera: str, msg):
        from ..vision.images import decode_image, ImageError
        now = time.monotonic()
        self.diagnostics.record_input(camera, now, stamp_to_ns(msg.header.stamp))
        index = self.camera_names.index(camera)
        try:
            image = decode_image(msg, self.part_network.spec.channel_order,
                                 tuple(int(v) for v in self.rig.image_sizes[index]))
        except ImageError as err:
            self._reject(camera, err.reason, f'camera {camera}: image rejected: {err}', now)
            return
        self._check_clock_offset(camera, msg, now)
        groups = self.sync.add(camera, stamp_to_ns(msg.header.stamp),
                               (image, msg.header.stamp, now, time.monotonic() - now), now)
        self._handle(groups)

    def _check_clock_offset(self, camera: str, msg, now: float):
        # Arrival on the listening clock: a message that waited while a frame was processed
        # did not come late from its camera.
        listening = now - self.diagnostics.busy_seconds
        event = self.clock_offsets.observe(camera, stamp_to_ns(msg.header.stamp), listening)
        if event is not None and event.kind == 'clock_offset':
            self.warnings.warn((camera, 'clock_offset'), event.detail, now)
        elif event is not None:
            self.warnings.info((camera, 'clock_offset_ok'), event.detail, now)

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
                         now, counts_input=False)
            return
        if warning:
            self.diagnostics.record_rejected(camera, 'camera_info_mismatch', now,
                                             counts_input=False)
            self.warnings.warn((camera, 'camera_info_mismatch'), warning, now)

    def _on_poll_timer(self):
        self._handle(self.sync.poll(time.monotonic()))

    # -- tracking -----------------------------------------------------------------------------

    def _handle_sync_events(self):
        now = time.monotonic()
        for event in self.sync.drain_events():
            key = (event.camera, event.kind)
            if event.kind == 'time_jump':
                # The cameras agree that time moved (bag loop): tracks and offsets start over.
                self.warnings.warn(key, event.detail + '; tracks reset', now)
                self.tracker.reset()
                # Reported with the next frame: the next step starts a new ended list.
                self._ended_by_reset += self.tracker.ended_track_ids
                self.clock_offsets.reset()
            elif event.kind == 'quarantined':
                self.warnings.warn(key, event.detail, now)
                self.clock_offsets.reset(event.camera)
            elif event.kind == 'camera_dead':
                self.warnings.warn(key, event.detail, now)
            else:
                self.warnings.info(key, event.detail, now)

    def _handle(self, groups):
        self._handle_sync_events()
        for group in groups:
            self._track(group)
        self.sync_poll.update(any(self.sync.pending().values()))

    def _track(self, group):
        fields = [group.messages[c][0] if c in group.messages else None
                  for c in self.camera_names]
        anchor = next(c for c in self.camera_names
                      if c in group.messages and group.stamps_ns[c] == group.stamp_ns)
        stamp = group.messages[anchor][1]
        first_arrival = min(m[2] for m in group.messages.values())
        began = time.monotonic()
        try:
            if self.part_network is not None:  # images -> part fields, one batched call
                fields = self.part_network.fields_or_none(fields)
            estimates = self.tracker.step(FrameFields.stack(fields, stamp=group.stamp))
        except Exception as err:  # noqa: B902 - a bad frame must not stop the node
            now = time.monotonic()
            self.diagnostics.record_failed_frame(now, busy=now - began)
            self.warnings.warn(('tracker', type(err).__name__),
                               f'tracker failed on frame {group.stamp:.3f}: {err!r}', now)
            return
        for index, (reason, detail) in self.tracker.rejected_cameras.items():
            camera = self.camera_names[index]
            self._reject(camera, reason, f'camera {camera}: part fields ignored for frame '
                         f'{group.stamp:.3f}: {detail}', time.monotonic())
        header = Header(stamp=stamp, frame_id=self.world_frame)
        config = self.tracker.config
        ended, self._ended_by_reset = self._ended_by_reset + self.tracker.ended_track_ids, []
        stepped = time.monotonic()
        message = skeleton_array_msg(
            estimates, header, self.confidence_threshold,
            frame_interval=self.frame_interval.update(group.stamp_ns),
            score_thresholds=(config.kill_threshold, config.trigger_threshold),
            ended_track_ids=ended)
        self.skeleton_pub.publish(message)
        if self.marker_pub is not None:
            self.marker_pub.publish(
                self.markers.build(estimates, header, ended))
        now = time.monotonic()
        confirmed = sum(1 for s in message.skeletons if s.state != TrackedSkeleton.TENTATIVE)
        self.diagnostics.record_frame(now, now - first_arrival, len(estimates), confirmed,
                                      group.missing, busy=now - began)
        if self.stage_log is not None:
            self.stage_log.record(group.stamp, sum(m[3] for m in group.messages.values()),
                                  began - first_arrival, self.tracker.last_stage_ms,
                                  now - stepped, now - began, len(estimates))

    def _publish_diagnostics(self):
        now = time.monotonic()
        self.diagnostics.set_sync_state(self.sync.stats.dropped, self.sync.dead_cameras,
                                        self.sync.quarantined, self.sync.stats.time_jumps, now)
        stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(self.diagnostics.build(stamp, now))


def main(args=None):
    """Run the tracker node until Ctrl-C; exit code 1 on a startup error."""
    return spin_node(TrackerNode, NODE_NAME, args)


if __name__ == '__main__':
    sys.exit(main())
