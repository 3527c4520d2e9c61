# Copyright 2026 The hilbert_coverage_ros Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
A robot host's own process under `--hosts`: its clock, its odometry relay to the base station.

A robot's clock does not stop when its Wi-Fi does: the orchestrator writes each step (int64 ns)
to this process's stdin, a pipe, and it publishes it on the host's clock topic, which the
robot's nodes read instead of /clock. It relays every RELAY_EVERY-th odometry to `link/odom`
with qos.link (what the base station's monitor reads: resent after a cut). The rest is the
harness's and crosses no network: its robot's latest odometry stamp in its slot of a shared
file (the orchestrator's back-pressure), the ground-truth track of the summary's rows and plot
(JSON, written when it stops).
"""

import argparse
import json
import mmap
import os
from pathlib import Path
import struct
import sys
import threading
from typing import Optional

from hilbert_coverage_ros.graph import GROUND_TRUTH_TOPIC, ODOM_TOPIC
from hilbert_coverage_ros.runtime.stop import StopRequest
from hilbert_coverage_ros.swarm.observer import RobotTrack

STEP = struct.Struct('<q')  # one clock step on the pipe: sim time in ns
LINK_ODOM_TOPIC = 'link/odom'  # relative: the relayed odometry, in the robot's namespace
RELAY_EVERY = 5  # 50 Hz odometry -> 10 Hz over the link: 8 cm apart at 0.8 m/s, 2 m cells
# Relayed messages kept for a resend: 5 minutes of a cut at 10 Hz (about 2 MB).
LINK_HISTORY = 3000


class StampSlots:
    """One int64 per robot in a shared file: the latest odometry stamp each host clock saw."""

    def __init__(self, path: Path, robots: int, create: bool = False) -> None:
        """Open (or create, zeroed) the slots file of `robots` robots."""
        size = STEP.size * robots
        if create:
            Path(path).write_bytes(bytes(size))
        with open(path, 'r+b') as file:
            self._map = mmap.mmap(file.fileno(), size)
        self.robots = robots

    def write(self, robot: int, stamp_ns: int) -> None:
        """Set robot's latest stamp."""
        STEP.pack_into(self._map, STEP.size * robot, stamp_ns)

    def read(self, robot: int) -> int:
        """Return robot's latest stamp (0: none yet)."""
        return STEP.unpack_from(self._map, STEP.size * robot)[0]

    def lagging(self, t_ns: int, robots: list) -> Optional[str]:
        """Return the first of `robots` (indices) whose odometry is stamped before t_ns."""
        return next((f'robot_{i}' for i in robots if self.read(i) < t_ns), None)


def write_track(track: RobotTrack, path: Path) -> None:
    """Write a track as JSON (what the orchestrator's observer shows of the robot)."""
    Path(path).write_text(json.dumps({
        'xy': track.xy, 'length_m': track.length_m, 'last_motion_s': track.last_motion_s,
        'last_t': track.last_t}), encoding='utf-8')


def read_track(path: Path) -> Optional[RobotTrack]:
    """Return a track written by write_track, or None if there is none (a killed host)."""
    try:
        data = json.loads(Path(path).read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return None
    return RobotTrack(xy=[tuple(p) for p in data['xy']], length_m=float(data['length_m']),
                      last_motion_s=float(data['last_motion_s']), last_t=float(data['last_t']))


def feed_clock(publish, done: threading.Event) -> None:
    """Publish every step read from stdin (the newest of those waiting) until it closes."""
    while True:
        data = os.read(0, STEP.size * 256)
        if not data:
            break
        whole = len(data) // STEP.size * STEP.size
        if whole:
            publish(STEP.unpack_from(data, whole - STEP.size)[0])
    done.set()


def main(argv: Optional[list] = None) -> int:
    """Run one robot host's clock (`python -m hilbert_coverage_ros.swarm.robot_host`)."""
    argv = sys.argv[1:] if argv is None else argv
    split = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    parser = argparse.ArgumentParser(prog='robot_host', description=__doc__.splitlines()[1])
    parser.add_argument('--slots', type=Path, required=True, help='shared stamps file')
    parser.add_argument('--robots', type=int, required=True, help='slots in the file')
    parser.add_argument('--index', type=int, required=True, help="this robot's slot")
    parser.add_argument('--track', type=Path, required=True, help='ground-truth track JSON')
    args = parser.parse_args(argv[:split])
    from hilbert_coverage_ros.runtime import conversions, msgs, qos
    from hilbert_coverage_ros.runtime.ros import RosSession  # imports rclpy
    from hilbert_coverage_ros.runtime.ros_swarm import SimClockPublisher

    slots = StampSlots(args.slots, args.robots)
    track = RobotTrack()
    with StopRequest() as stop:
        session = RosSession('robot_host', ['robot_host'] + argv[split:])
        try:
            clock = SimClockPublisher(session.node, 1.0)
            node = session.node
            relay = node.create_publisher(msgs.Odometry, LINK_ODOM_TOPIC, qos.link(LINK_HISTORY))
            received = [0]

            def on_odom(msg) -> None:
                slots.write(args.index, conversions.odometry_to_pose(msg).stamp_ns)
                if received[0] % RELAY_EVERY == 0:
                    relay.publish(msg)
                received[0] += 1
            node.create_subscription(msgs.Odometry, ODOM_TOPIC, on_odom, qos.SENSOR)

            def on_truth(msg) -> None:
                state = conversions.odometry_to_pose(msg)
                track.add(state.stamp_ns * 1e-9, state.x, state.y)
            node.create_subscription(msgs.Odometry, GROUND_TRUTH_TOPIC, on_truth, qos.SENSOR)
            closed = threading.Event()
            threading.Thread(target=feed_clock, args=(clock.publish, closed), daemon=True).start()
            while stop.signal is None and not closed.is_set():
                session.spin_once(0.1)
        finally:
            write_track(track, args.track)
            session.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
