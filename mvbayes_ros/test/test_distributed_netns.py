# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The distributed pipeline across a network: hosts made of Linux network namespaces.

Two namespaces stand for two machines, each joined by a veth pair to a bridge in this
machine's own namespace (a third machine, where this test plays the cameras and consumes the
skeletons):

    host "cameras" (10.213.X.2): part_fields producer of all three cameras (one process)
    host "tracker" (10.213.X.3): tracker, part-field mode
    this namespace (10.213.X.1, bridge): camera player, skeleton consumer

Discovery goes to static peers (ROS_STATIC_PEERS, range SUBNET: OFF would switch the static
peers off too) and Fast DDS gets a UDP-only profile, so nothing can take the shared-memory
shortcut between processes of one kernel: every message crosses a veth link, which the byte
counters of the tracker host's interface show. This namespace's participant is limited to the
bridge address (interfaceWhiteList), so no discovery traffic leaves through the real network.
Needs root and iproute2; skipped otherwise. Nothing outside this machine is touched: the
addresses are private, the bridge has no uplink.
"""
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from distributed_helpers import (Child, child_env, confirmed_errors,  # noqa: E402, I100
                                 Player, Scene, tracker_command)

NUM_FRAMES = 40
# The player publishes at 3.3 Hz: tracker, producer and player share two cores in CI, and
# the part fields cross the veth link as fragmented UDP (no shared memory between hosts).
PERIOD_S = 0.3
STARTUP_TIMEOUT_S = 45.0
DRAIN_TIMEOUT_S = 15.0
UDP_ONLY_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_only</transport_id>
      <type>UDPv4</type>{whitelist}
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="mvbayes_udp_only" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>udp_only</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
"""


def _ip(*args, netns=None, check=True):
    command = ['ip'] + (['netns', 'exec', netns, 'ip'] if netns else []) + list(args)
    return subprocess.run(command, capture_output=True, text=True, timeout=10, check=check)


class Hosts:
    """Two namespaces on a bridge; removed again by close()."""

    def __init__(self):
        """Create namespaces, veth pairs and the bridge; raise OSError when not allowed."""
        tag = os.getpid() % 10000
        subnet = 10 + os.getpid() % 200
        self.bridge = f'mvbbr{tag}'
        self.names = {'cameras': f'mvb_cam_{tag}', 'tracker': f'mvb_trk_{tag}'}
        self.addresses = {'root': f'10.213.{subnet}.1', 'cameras': f'10.213.{subnet}.2',
                          'tracker': f'10.213.{subnet}.3'}
        self.interfaces = {}
        self._made = []
        try:
            _ip('link', 'add', self.bridge, 'type', 'bridge')
            self._made.append(('link', self.bridge))
            _ip('link', 'set', self.bridge, 'type', 'bridge', 'mcast_snooping', '0',
                check=False)
            _ip('addr', 'add', f'{self.addresses["root"]}/24', 'dev', self.bridge)
            _ip('link', 'set', self.bridge, 'up')
            for index, (role, netns) in enumerate(self.names.items()):
                _ip('netns', 'add', netns)
                self._made.append(('netns', netns))
                outer, inner = f'mvbv{tag}o{index}', f'mvbv{tag}i{index}'
                _ip('link', 'add', outer, 'type', 'veth', 'peer', 'name', inner)
                self._made.append(('link', outer))
                _ip('link', 'set', inner, 'netns', netns)
                _ip('link', 'set', outer, 'master', self.bridge)
                _ip('link', 'set', outer, 'up')
                _ip('addr', 'add', f'{self.addresses[role]}/24', 'dev', inner, netns=netns)
                _ip('link', 'set', inner, 'up', netns=netns)
                _ip('link', 'set', 'lo', 'up', netns=netns)
                self.interfaces[role] = inner
        except (subprocess.CalledProcessError, OSError) as err:
            self.close()
            detail = getattr(err, 'stderr', '') or str(err)
            raise OSError(f'cannot build the network namespaces: {detail.strip()}') from err

    def env(self, role: str, profile: str) -> dict:
        """Environment of a process on host role: unicast discovery of the other hosts."""
        peers = ';'.join(a for r, a in self.addresses.items() if r != role)
        return {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_STATIC_PEERS': peers,
                'FASTRTPS_DEFAULT_PROFILES_FILE': profile,
                'FASTDDS_DEFAULT_PROFILES_FILE': profile, 'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp'}

    def prefix(self, role: str):
        """Command prefix that runs a command on host role."""
        return ['ip', 'netns', 'exec', self.names[role]]

    def rx_bytes(self, role: str) -> int:
        """Bytes received so far by host role's network interface."""
        result = subprocess.run(self.prefix(role) + [
            'cat', f'/sys/class/net/{self.interfaces[role]}/statistics/rx_bytes'],
            capture_output=True, text=True, timeout=10, check=True)
        return int(result.stdout.strip())

    def close(self):
        """Remove everything that was made, newest first."""
        for kind, name in reversed(self._made):
            if kind == 'netns':
                _ip('netns', 'del', name, check=False)
            else:
                _ip('link', 'del', name, check=False)
        self._made = []


def _netns_unavailable():
    if not sys.platform.startswith('linux'):
        return 'network namespaces are Linux only'
    if shutil.which('ip') is None:
        return 'iproute2 (ip) is not installed'
    if os.geteuid() != 0:
        return 'creating network namespaces needs root'
    if os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') != 'rmw_fastrtps_cpp':
        return 'the UDP-only transport profile is Fast DDS specific'
    return None


def producer_command(scene):
    """One producer for all three cameras, uint8 on the wire."""
    return [sys.executable, '-m', 'mvbayes_ros.ros.part_fields_node', '--ros-args',
            '-p', f"cameras:=[{', '.join(repr(n) for n in scene.names)}]",
            '-p', f'part_network_model_path:={scene.model}', '-p', 'encoding:=uint8',
            '-p', 'input_reliability:=reliable', '-p', 'input_depth:=20',
            '-p', 'output_reliability:=reliable', '-p', 'output_depth:=20',
            '-p', 'queue_depth:=20', '-p', 'num_threads:=1', '-p', 'batch_wait:=0.05']


def play(workdir: str, out: str, tracker_netns: str, tracker_interface: str):
    """Run in a child process in this namespace: play the cameras, record what comes back.

    A process of its own, because Fast DDS reads its XML profile once per process: the
    test process has used ROS (other test files) before, with other settings.
    """
    scene = Scene(Path(workdir), NUM_FRAMES)
    player = Player(scene, 'mvbayes_test_netns_player')

    def rx_bytes():
        result = subprocess.run(['ip', 'netns', 'exec', tracker_netns, 'cat',
                                 f'/sys/class/net/{tracker_interface}/statistics/rx_bytes'],
                                capture_output=True, text=True, timeout=10, check=True)
        return int(result.stdout.strip())
    try:
        node = player.node
        player.wait_until(
            lambda: all(p.get_subscription_count() for p in player.image_pubs)
            and all(node.count_subscribers(f'/{n}/part_fields') >= 2 for n in scene.namespaces)
            and node.count_publishers('/skeletons'),
            STARTUP_TIMEOUT_S, 'producer and tracker across the namespaces')
        player.spin_for(0.5)
        rx_before = rx_bytes()
        for k in range(NUM_FRAMES):
            player.publish_frame(k)
            player.spin_for(PERIOD_S)
        last = NUM_FRAMES - 1
        player.wait_until(lambda: last in player.tracked([last]), DRAIN_TIMEOUT_S,
                          'the last frame')
        tracked = {}
        for frame, message in player.tracked(range(NUM_FRAMES)).items():
            ids, errors = confirmed_errors(scene, message)
            tracked[frame] = [ids, [float(e) for e in errors]]
        Path(out).write_text(json.dumps({
            'rx_bytes': rx_bytes() - rx_before, 'tracked': tracked,
            'fields': {n: len(v) for n, v in player.fields.items()}}))
    finally:
        player.close()


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    reason = _netns_unavailable()
    if reason:
        pytest.skip(reason)
    try:
        hosts = Hosts()
    except OSError as err:
        pytest.skip(str(err))
    workdir = tmp_path_factory.mktemp('netns')
    profile = workdir / 'fastdds_udp_only.xml'
    profile.write_text(UDP_ONLY_PROFILE.format(whitelist=''))
    root_profile = workdir / 'fastdds_udp_bridge_only.xml'
    root_profile.write_text(UDP_ONLY_PROFILE.format(
        whitelist='\n      <interfaceWhiteList><address>'
        f'{hosts.addresses["root"]}</address></interfaceWhiteList>'))
    scene = Scene(workdir, NUM_FRAMES)
    (workdir / 'player').mkdir()
    out = workdir / 'player.json'
    children = []
    result = {}
    try:
        tracker = Child('tracker', tracker_command(scene),
                        child_env(hosts.env('tracker', str(profile))), hosts.prefix('tracker'))
        producer = Child('producer', producer_command(scene),
                         child_env(hosts.env('cameras', str(profile))), hosts.prefix('cameras'))
        children = [tracker, producer]
        player = Child('player', [sys.executable, __file__, str(workdir / 'player'), str(out),
                                  hosts.names['tracker'], hosts.interfaces['tracker']],
                       child_env(hosts.env('root', str(root_profile))))
        children.append(player)
        try:
            player.process.wait(timeout=STARTUP_TIMEOUT_S + NUM_FRAMES * (PERIOD_S + 0.1)
                                + DRAIN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            player.kill()
        assert player.process.returncode == 0 and out.is_file(), \
            '\n'.join(f'--- {c.name}:\n{c.output[-2000:]}' for c in children)
        result.update(json.loads(out.read_text()))
    finally:
        result['codes'] = {c.name: c.stop() for c in children}
        result['outputs'] = {c.name: c.output for c in children}
        hosts.close()
    return result


def test_tracking_across_hosts(run):
    tracked = {int(f): v for f, v in run['tracked'].items() if int(f) >= 10}
    assert len(tracked) >= NUM_FRAMES - 12, run['outputs']['tracker'][-3000:]
    ids = set()
    for frame, (frame_ids, errors) in tracked.items():
        assert len(frame_ids) == 2 and max(errors) < 0.1, (frame, frame_ids, errors)
        ids.add(tuple(frame_ids))
    assert len(ids) == 1, ids


def test_part_fields_crossed_the_veth_link(run):
    # The tracker host received at least every frame's three uint8 part-field messages.
    assert all(count >= NUM_FRAMES - 2 for count in run['fields'].values()), run['fields']
    cells = 45 * 60 * (14 + 28)   # 480 x 360 at stride 8, 14 confidence + 28 PAF planes
    assert run['rx_bytes'] > 0.9 * 3 * NUM_FRAMES * cells, run['rx_bytes']


def test_clean_shutdown(run):
    for name, code in run['codes'].items():
        assert code == 0, (name, run['outputs'][name][-3000:])
        assert 'Traceback' not in run['outputs'][name]


if __name__ == '__main__':
    play(*sys.argv[1:5])
