# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Shared pieces of the test_distributed_* tests: a scene, processes, a player and consumer.

The pipeline is the distributed one of docs/distributed.md: one ``part_fields`` producer
process per camera (images -> part fields with the field-codec network of vision.field_codec,
so the fields are exact and the network cheap), the ``tracker`` process in part-field mode,
and this test process, which plays the cameras (sensor_msgs/Image, camera_info) and consumes
the tracker's skeletons, its diagnostics and the producers' part fields.
"""
import json
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from mvbayes_ros.core.fields import PartFields
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
from mvbayes_ros.ros.conversions import camera_namespace
from mvbayes_ros.vision import field_codec
from mvbayes_ros.vision.images import encode_raw
from node_process import package_env, quick_tracker_command, stamp_of  # noqa: I100
import numpy as np

FPS = 25.0
IMAGE_SIZE = (480, 360)
# Per camera: (encoding, field_downsample) of its producer; every wire encoding is exercised.
PRODUCER_ENCODINGS = (('float32', 1), ('uint8', 1), ('uint8', 2))


class Scene:
    """A synthetic 3-camera scene with two people, its images, calibration and codec model."""

    def __init__(self, workdir: Path, num_frames: int, seed: int = 1):
        """Render num_frames frames; write calibration.json and codec.onnx into workdir."""
        self.rig = make_ring_rig(3, image_size=IMAGE_SIZE)
        scene = SyntheticScene(self.rig, SceneConfig(num_people=2, num_frames=num_frames,
                                                     fps=FPS), seed=seed)
        self.frames = [scene.frame(k) for k in range(num_frames)]
        self.images = [[field_codec.encode_image(field_codec.coco_raw_from_fields(PartFields(
            f.fields.conf[c], f.fields.paf[c], 8.0))) for c in range(3)] for f in self.frames]
        self.names = [c.name for c in self.rig.cameras]
        self.namespaces = [camera_namespace(n) for n in self.names]
        self.calibration = workdir / 'calibration.json'
        data = {}
        for camera in self.rig.cameras:
            rt = np.hstack([camera.R, camera.t[:, None]])
            data[camera.name] = {'K': camera.K.ravel().tolist(), 'RT': rt.ravel().tolist(),
                                 'imgSize': [camera.width, camera.height]}
        self.calibration.write_text(json.dumps(data))
        self.model = field_codec.write_decoder(workdir / 'codec.onnx', IMAGE_SIZE[0])


def child_env(extra=None) -> dict:
    """Environment of a child process: this source tree first on PYTHONPATH, unbuffered."""
    env = dict(package_env(), PYTHONUNBUFFERED='1')
    env.update(extra or {})
    return env


class Child:
    """A child process whose output is collected by a thread (no pipe can fill up)."""

    def __init__(self, name, command, env, prefix=()):
        """Start command (after prefix, e.g. ip netns exec NS)."""
        self.name = name
        self.lines = []
        self.process = subprocess.Popen(list(prefix) + list(command), env=env,
                                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                        text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.process.stdout:
            self.lines.append(line)

    @property
    def output(self) -> str:
        """Everything the child printed so far."""
        return ''.join(self.lines)

    def alive(self) -> bool:
        """Whether the process still runs."""
        return self.process.poll() is None

    def kill(self):
        """SIGKILL: the process dies without any clean-up (a crashed or unplugged machine)."""
        if self.alive():
            self.process.kill()
        self.process.wait(timeout=10)
        self._reader.join(timeout=5)

    def stop(self, timeout=15.0) -> int:
        """SIGINT (clean rclpy shutdown), SIGKILL after timeout; return the exit code."""
        if self.alive():
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        self._reader.join(timeout=5)
        return self.process.returncode


def producer_command(scene: Scene, camera: int):
    """Command line of the part_fields producer of one camera."""
    encoding, downsample = PRODUCER_ENCODINGS[camera]
    return [sys.executable, '-m', 'mvbayes_ros.ros.part_fields_node', '--ros-args',
            '-r', f'__node:=part_fields_{scene.namespaces[camera]}',
            '-p', f'cameras:=[{scene.names[camera]!r}]',
            '-p', f'part_network_model_path:={scene.model}',
            '-p', f'encoding:={encoding}', '-p', f'field_downsample:={downsample}',
            '-p', 'input_reliability:=reliable', '-p', 'input_depth:=20',
            '-p', 'output_reliability:=reliable', '-p', 'output_depth:=20',
            '-p', 'queue_depth:=20', '-p', 'num_threads:=1', '-p', 'diagnostics_period:=0.5']


def tracker_command(scene: Scene):
    """Command line of the tracker in part-field mode, tuned for a quick test."""
    return quick_tracker_command(scene.names, scene.calibration, sync_max_delay=0.4,
                                 sync_camera_timeout=0.8, diagnostics_period=0.3)


def frame_of(message) -> int:
    """Frame number of a message stamped k / FPS."""
    return int(round(stamp_of(message) * FPS))


class Player:
    """This test's ROS side: plays the cameras and records what comes back."""

    def __init__(self, scene: Scene, node_name: str = 'mvbayes_test_distributed_player'):
        """Create publishers and subscriptions in a private rclpy context."""
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from diagnostic_msgs.msg import DiagnosticArray
        from mvbayes_msgs.msg import PartFields as PartFieldsMsg
        from mvbayes_msgs.msg import TrackedSkeletonArray
        from sensor_msgs.msg import CameraInfo, Image
        self._rclpy = rclpy
        self.scene = scene
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node(node_name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.skeletons = []
        self.diagnostics = []
        self.fields = {n: [] for n in scene.namespaces}
        self.node.create_subscription(TrackedSkeletonArray, '/skeletons',
                                      self.skeletons.append, qos)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                      qos)
        for namespace in scene.namespaces:
            self.node.create_subscription(
                PartFieldsMsg, f'/{namespace}/part_fields',
                lambda msg, n=namespace: self.fields[n].append(
                    (frame_of(msg), msg.encoding, float(msg.stride), time.monotonic())), qos)
        self.image_pubs = [self.node.create_publisher(Image, f'/{n}/image_raw', qos)
                           for n in scene.namespaces]
        self.info_pubs = [self.node.create_publisher(CameraInfo, f'/{n}/camera_info', qos)
                          for n in scene.namespaces]
        self._image_type, self._info_type = Image, CameraInfo

    def _on_diagnostics(self, msg):
        if any(s.name.startswith('mvbayes_tracker') for s in msg.status):
            self.diagnostics.append((time.monotonic(), msg))

    def spin_for(self, seconds: float):
        """Process callbacks for a while."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def wait_until(self, condition, timeout: float, what: str, children=()):
        """Spin until condition() holds; AssertionError after timeout or if a child died."""
        deadline = time.monotonic() + timeout
        while not condition():
            for child in children:
                assert child.alive(), f'{child.name} exited:\n{child.output[-3000:]}'
            assert time.monotonic() < deadline, f'timed out after {timeout} s waiting for ' \
                f'{what}'
            self.spin_for(0.1)

    def publish_frame(self, k: int, cameras=None):
        """Publish frame k's images and camera_info of the given cameras (default: all)."""
        from std_msgs.msg import Header
        stamp = Header().stamp
        stamp.sec, stamp.nanosec = divmod(int(round(k * 1e9 / FPS)), 1_000_000_000)
        for c, camera in enumerate(self.scene.rig.cameras):
            if cameras is not None and c not in cameras:
                continue
            info = self._info_type(width=camera.width, height=camera.height)
            info.header.stamp = stamp
            info.k = camera.K.ravel().tolist()
            self.info_pubs[c].publish(info)
            width, height, step, data = encode_raw(self.scene.images[k][c], 'rgb8', 'rgb')
            image = self._image_type(width=width, height=height, step=step, encoding='rgb8',
                                     data=data)
            image.header.stamp = stamp
            image.header.frame_id = f'{self.scene.namespaces[c]}_optical'
            self.image_pubs[c].publish(image)

    def tracked(self, frames) -> dict:
        """Frame -> the skeleton message of that frame, for the frames given."""
        wanted = set(frames)
        return {frame_of(m): m for m in self.skeletons if frame_of(m) in wanted}

    def tracking_value(self, key: str, before: float = None):
        """Value of the tracker's 'tracking' diagnostics key in the last message (before t)."""
        for when, msg in reversed(self.diagnostics):
            if before is not None and when > before:
                continue
            for status in msg.status:
                if status.name == 'mvbayes_tracker: tracking':
                    return {kv.key: kv.value for kv in status.values}[key]
        return None

    def close(self):
        """Destroy the node and shut the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.shutdown(context=self.context)


def confirmed_errors(scene: Scene, message):
    """(sorted confirmed track ids, mean joint error (m) of each against the nearest person)."""
    from mvbayes_msgs.msg import TrackedSkeleton
    ids, errors = [], []
    truth = scene.frames[frame_of(message)].joints
    for skeleton in message.skeletons:
        if skeleton.state != TrackedSkeleton.CONFIRMED:
            continue
        joints = np.array([[p.x, p.y, p.z] for p in skeleton.joints])
        valid = np.array(skeleton.joint_valid)
        ids.append(skeleton.track_id)
        errors.append(min(np.linalg.norm(joints[valid] - t[valid], axis=1).mean()
                          for t in truth) if valid.sum() else np.inf)
    return sorted(ids), errors
