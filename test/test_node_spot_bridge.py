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

"""The Spot bridge on SimNode: forwarding, watchdog stops, keep-out drops, rejections, status."""

from hilbert_coverage_ros.motion import sampling
from hilbert_coverage_ros.nodes import spot_bridge as node_module
from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimNode
from hilbert_coverage_ros.nodes.spot_bridge import SpotBridgeNode
from hilbert_coverage_ros.robots import safety
from hilbert_coverage_ros.robots.safety import parse_keep_out_zones
from hilbert_coverage_ros.robots.sdk import ClockSkew, CommandResult, LeaseInfo
from hilbert_coverage_ros.runtime import conversions, msgs
from hilbert_coverage_ros.runtime.sim import SimNode
from hilbert_coverage_ros.runtime.sim_clock import SimTime
from node_harness import NodeGraph, raising
import numpy as np
import pytest


class Graph(NodeGraph):
    """A bridge in /robot_0 and a probe playing odometry and trajectories, recording commands."""

    def __init__(self, **overrides):
        super().__init__(SpotBridgeNode, 'spot_bridge', '/robot_0', start_time_ns=5_000_000_000,
                         overrides=overrides)
        self.trajectory = self.publisher(msgs.MultiDOFJointTrajectory, 'trajectory')
        self.odom = self.publisher(msgs.Odometry, 'odom')
        self.commands = self.record(msgs.MultiDOFJointTrajectory, 'sdk/se2_trajectory')
        self.status = self.record(msgs.DiagnosticArray, 'status')
        self.odom_timer = self.probe.create_timer(0.02, self.publish_odom)

    def publish_odom(self):
        self.odom.publish(conversions.odometry(1.0, 1.0, 0.0, 0.0, 0.0, 0.0, self.executor.now_ns))

    def plan(self, points, frame_id='map', v_max=0.8):
        traj = sampling.time_parameterize(np.asarray(points, float), v_max=v_max, a_max=0.5,
                                          omega_max=0.9)
        return traj, conversions.multi_dof_joint_trajectory(
            traj.t, traj.x, traj.y, traj.theta, traj.vx, traj.vy, traj.omega,
            self.executor.now_ns, frame_id=frame_id)

    def setpoints(self, t, x, y, reference_ns=None):
        """Build a message of raw SE(2) poses, heading 0, not time-parameterised."""
        zeros = np.zeros(len(t))
        return conversions.multi_dof_joint_trajectory(
            t, x, y, zeros, zeros, zeros, zeros,
            self.executor.now_ns if reference_ns is None else reference_ns)

    def send(self, msg, seconds=0.05):
        self.trajectory.publish(msg)
        self.executor.spin_for(seconds)

    def stops(self):
        return [c for c in self.commands if not c.points]

    def statuses(self):
        return {s['name']: s for s in conversions.statuses_from_diagnostic_array(self.status[-1])}


def test_topics_and_types():
    graph = Graph()
    topics = graph.executor.topic_types()
    assert topics['/robot_0/trajectory'] == 'trajectory_msgs/msg/MultiDOFJointTrajectory'
    assert topics['/robot_0/sdk/se2_trajectory'] == topics['/robot_0/trajectory']
    assert topics['/robot_0/odom'] == 'nav_msgs/msg/Odometry'
    assert topics['/robot_0/status'] == 'diagnostic_msgs/msg/DiagnosticArray'


def test_forwards_a_trajectory_in_the_command_frame_with_its_reference_time():
    graph = Graph()
    graph.executor.spin_for(0.1)
    traj, msg = graph.plan([[1.0, 1.0], [3.0, 1.0]])
    graph.send(msg)
    assert len(graph.commands) == 1
    command = conversions.se2_from_trajectory(graph.commands[0])
    assert command.frame_id == 'odom'
    assert command.reference_ns == conversions.time_to_ns(msg.header.stamp)
    assert np.allclose(command.t, traj.t) and np.allclose(command.x, traj.x)
    assert np.allclose(command.theta, traj.theta)
    graph.executor.spin_for(1.0)
    status = graph.statuses()
    assert status['spot_bridge/lease']['message'] == 'held'
    assert status['spot_bridge/watchdog']['message'] == 'ok'
    assert status['spot_bridge/last_command']['message'].startswith('sent')
    assert status['spot_bridge/last_command']['values']['commands_sent'] == '1'
    assert {'spot_bridge/estop', 'spot_bridge/time_sync', 'spot_bridge/keep_out'} <= set(status)


def test_stale_odometry_stops_the_robot():
    graph = Graph(odom_timeout_s=0.3)
    graph.executor.spin_for(0.1)
    _, msg = graph.plan([[1.0, 1.0], [9.0, 1.0]])
    graph.send(msg)
    graph.odom_timer.cancel()  # odometry dies mid-trajectory
    graph.executor.spin_for(0.6)
    assert len(graph.stops()) == 1
    assert any('watchdog: odometry stale' in w for w in graph.warnings())
    graph.executor.spin_for(1.0)
    assert len(graph.stops()) == 1  # one stop, not a stream
    assert graph.statuses()['spot_bridge/watchdog']['level'] == 1  # WARN
    _, again = graph.plan([[1.0, 1.0], [3.0, 1.0]])
    graph.send(again)  # and nothing moves the robot while odometry is stale
    assert len(graph.commands) == 2
    assert 'watchdog holds the robot' in graph.warnings()[-1]


def test_frozen_odometry_stops_the_robot_within_odom_timeout_of_its_stamp():
    graph = Graph(odom_timeout_s=0.3)
    graph.executor.spin_for(0.1)
    graph.send(graph.plan([[1.0, 1.0], [9.0, 1.0]])[1])
    frozen_ns = graph.executor.now_ns
    graph.odom_timer.cancel()  # the driver keeps publishing, always the same sample
    graph.odom_timer = graph.probe.create_timer(0.02, lambda: graph.odom.publish(
        conversions.odometry(1.0, 1.0, 0.0, 0.0, 0.0, 0.0, frozen_ns)))
    graph.executor.spin_for(0.3)
    assert graph.stops() == []
    graph.executor.spin_for(0.15)  # odom_timeout_s + one control period after that stamp
    assert len(graph.stops()) == 1
    assert any('frozen or reordered odometry' in w for w in graph.warnings())
    assert any('watchdog: odometry stale' in w for w in graph.warnings())


class SteppedClock:
    """The bridge's ROS clock, stepped by offset_ns against the executor's steady one."""

    def __init__(self, executor):
        self.executor = executor
        self.offset_ns = 0

    def now(self):
        return SimTime(nanoseconds=self.executor.now_ns + self.offset_ns)


@pytest.mark.parametrize('step_s', [100.0, -4.0])
def test_a_step_of_ros_time_neither_blinds_nor_trips_the_watchdog(step_s):
    graph = Graph(odom_timeout_s=0.3, setpoint_timeout_s=0.5)
    clock = SteppedClock(graph.executor)
    graph.node.get_clock = lambda: clock
    graph.executor.spin_for(0.1)
    graph.send(graph.plan([[1.0, 1.0], [9.0, 1.0]])[1])  # about 12 s long
    clock.offset_ns = int(step_s * 1e9)  # an NTP step, a restarted /clock
    graph.executor.spin_for(2.0)
    assert graph.stops() == []  # not tripped: odometry keeps coming, stamped as before
    graph.odom_timer.cancel()  # and not blind: lost odometry still stops the robot
    graph.executor.spin_for(0.45)
    assert len(graph.stops()) == 1
    assert 'watchdog: odometry stale' in graph.warnings()[-1]


def test_absurd_odometry_counts_as_none_and_stops_the_robot():
    graph = Graph(odom_timeout_s=0.3)
    graph.executor.spin_for(0.1)
    graph.send(graph.plan([[1.0, 1.0], [9.0, 1.0]])[1])
    graph.odom_timer.cancel()
    graph.odom_timer = graph.probe.create_timer(0.02, lambda: graph.odom.publish(
        conversions.odometry(1e308, 1.0, 0.0, 0.0, 0.0, 0.0, graph.executor.now_ns)))
    graph.executor.spin_for(0.6)
    assert len(graph.stops()) == 1 and graph.log('ERROR') == []
    assert any('odom: rejected: odom: position' in w for w in graph.warnings())


def test_stale_setpoints_stop_the_robot_after_the_trajectory_ends():
    graph = Graph(setpoint_timeout_s=0.5)
    graph.executor.spin_for(0.1)
    traj, msg = graph.plan([[1.0, 1.0], [3.0, 1.0]])
    graph.send(msg)
    graph.executor.spin_for(traj.duration + 0.3)
    assert graph.stops() == []  # within the trajectory and the timeout
    graph.executor.spin_for(0.5)
    assert len(graph.stops()) == 1
    assert any('setpoints stale' in w for w in graph.warnings())


def test_a_trajectory_into_a_keep_out_zone_is_dropped():
    graph = Graph(keep_out_zones='4.0 0.0 5.0 2.0', keep_out_margin_m=0.2)
    graph.executor.spin_for(0.1)
    _, msg = graph.plan([[1.0, 1.0], [7.0, 1.0]])
    graph.send(msg)
    assert graph.commands == []
    assert 'keep-out zone' in graph.warnings()[-1]
    _, clear = graph.plan([[1.0, 1.0], [3.5, 1.0]])  # stops 0.3 m short of the inflated zone
    graph.send(clear, seconds=1.0)
    assert len(graph.commands) == 1
    values = graph.statuses()['spot_bridge/keep_out']['values']
    assert values == {'zones': '1', 'drops': '1'}


def test_bad_trajectories_are_rejected_and_never_reach_the_robot():
    graph = Graph()
    graph.executor.spin_for(0.1)
    graph.send(msgs.make('trajectory_msgs/msg/MultiDOFJointTrajectory',
                         header=conversions.header(graph.executor.now_ns, 'map')))
    graph.send(graph.plan([[1.0, 1.0], [3.0, 1.0]], frame_id='odom')[1])
    nan = graph.plan([[1.0, 1.0], [3.0, 1.0]])[1]
    nan.points[3].transforms[0].translation.y = float('nan')
    graph.send(nan)
    graph.send(graph.plan([[1.0, 1.0], [9.0, 1.0]], v_max=3.0)[1])  # above the 1 m/s cap
    old = graph.plan([[1.0, 1.0], [3.0, 1.0]])[1]
    graph.executor.spin_for(3.0)
    graph.send(old)  # reference time 3 s ago
    assert graph.commands == []
    assert graph.warned('no setpoints', "frame_id 'odom'", 'non-finite', 'exceeds v_max', 'stale')


def test_a_trajectory_that_does_not_start_at_the_robot_is_refused_whatever_its_length():
    graph = Graph()  # odometry at (1, 1)
    graph.executor.spin_for(0.1)
    graph.send(graph.setpoints([0.0], [5.0], [1.0]))  # one point, 4 m away
    graph.send(graph.plan([[3.0, 1.0], [5.0, 1.0]])[1])  # a plan starting 2 m away
    # Due 1.5 s ago: the setpoint due now lies 1.2 m along, although points[0] is at the robot.
    graph.send(graph.setpoints([0.0, 6.0], [1.0, 5.8], [1.0, 1.0],
                               reference_ns=graph.executor.now_ns - 1_500_000_000))
    assert graph.commands == []
    assert graph.warned('starts 4.00 m from the robot', 'starts 2.00 m', 'starts 1.20 m')
    assert 'max_start_offset_m 0.5' in graph.warnings()[0]
    graph.send(graph.setpoints([0.0], [1.3], [1.0]))  # within the 0.5 m tolerance
    graph.send(graph.plan([[1.2, 1.2], [3.0, 1.0]])[1])
    assert len(graph.commands) == 2
    graph.executor.spin_for(1.0)
    assert graph.statuses()['spot_bridge/last_command']['values']['start_offset_drops'] == '3'


def test_the_approach_to_the_first_setpoint_is_gated_for_zones_and_speed():
    graph = Graph(keep_out_zones='1.2 0.0 1.3 2.0', keep_out_margin_m=0.0)
    graph.executor.spin_for(0.1)
    # The setpoints all lie east of the thin zone, the robot west of it.
    graph.send(graph.plan([[1.4, 1.0], [3.0, 1.0]])[1])
    assert graph.commands == [] and 'approach' in graph.warnings()[-1]
    assert 'keep-out zone' in graph.warnings()[-1]
    graph = Graph(max_start_offset_m=0.5)
    graph.executor.spin_for(0.1)
    # 0.45 m to cover in 0.1 s (4.5 m/s) before points[0] is due, the cap is 1 m/s.
    graph.send(graph.setpoints([0.1], [1.45], [1.0]))
    assert graph.commands == [] and 'on the approach' in graph.warnings()[-1]
    graph.send(graph.setpoints([1.0], [1.45], [1.0]))  # 0.45 m/s
    assert len(graph.commands) == 1


class RobotGraph(NodeGraph):
    """A bridge driving the simulated robot (kinematic_sim, at (1, 1)); the probe plays plans."""

    def __init__(self, bridge=None, robot=None):
        super().__init__(SpotBridgeNode, 'spot_bridge', '/robot_0', start_time_ns=5_000_000_000,
                         overrides=bridge or {})
        self.sim_node = SimNode('kinematic_sim', '/robot_0', self.executor,
                                parameter_overrides={'start_x_m': 1.0, 'start_y_m': 1.0,
                                                     **(robot or {})})
        self.sim = KinematicSimNode(self.sim_node)
        self.trajectory = self.publisher(msgs.MultiDOFJointTrajectory, 'trajectory')
        self.truth = self.record(msgs.Odometry, 'ground_truth')

    def drive(self, t, x, y, seconds):
        """Send raw setpoints (heading 0) due now; return the ground truth (x, y, speed) after."""
        zeros = np.zeros(len(t))
        self.trajectory.publish(conversions.multi_dof_joint_trajectory(
            t, x, y, zeros, zeros, zeros, zeros, self.executor.now_ns))
        start = len(self.truth)
        self.executor.spin_for(seconds)
        poses = [conversions.odometry_to_pose(m) for m in self.truth[start:]]
        return np.array([[p.x, p.y, np.hypot(p.vx, p.vy)] for p in poses])


ZONE = '4.0 0.0 5.0 2.0'


def test_the_robot_never_lunges_at_a_far_setpoint_nor_crosses_a_zone_to_reach_it():
    # Before: a one-point trajectory 8 m away passed every check (no segment to test), the
    # robot drove at its own 1.6 m/s through the zone on the way, and stood at the target.
    graph = RobotGraph(bridge={'keep_out_zones': ZONE}, robot={'keep_out_zones': ZONE})
    graph.executor.spin_for(0.5)
    truth = graph.drive([0.0], [9.0], [1.0], seconds=10.0)
    assert 'starts 8.00 m from the robot' in graph.warnings()[-1]
    assert np.allclose(truth[:, :2], [1.0, 1.0], atol=0.01) and truth[:, 2].max() < 0.01
    # Within the tolerance the catch-up stays under the bridge's 1 m/s cap.
    truth = graph.drive([0.0], [1.5], [1.0], seconds=4.0)
    assert np.allclose(truth[-1, :2], [1.5, 1.0], atol=0.02)
    assert truth[:, 2].max() <= 1.0


def test_the_simulated_robot_guards_its_zones_when_the_bridge_does_not():
    # A bridge without zones and with any start offset allowed: the robot side still refuses.
    graph = RobotGraph(bridge={'max_start_offset_m': 100.0, 'max_speed_mps': 2.0},
                       robot={'keep_out_zones': ZONE})
    graph.executor.spin_for(0.5)
    truth = graph.drive([0.0], [9.0], [1.0], seconds=10.0)
    assert graph.sim_node.get_logger().lines('WARN')[-1].endswith('enters a keep-out zone')
    zone = safety.parse_keep_out_zones(ZONE, safety.KEEP_OUT_MARGIN_M)[0]
    assert not zone.contains(truth[:, :2]).any()
    assert np.allclose(truth[:, :2], [1.0, 1.0], atol=0.01)


def test_no_odometry_yet_holds_the_robot():
    graph = Graph()
    graph.odom_timer.cancel()
    graph.send(graph.plan([[1.0, 1.0], [3.0, 1.0]])[1])
    assert graph.commands == [] and 'no odometry received' in graph.warnings()[-1]
    graph.send(graph.setpoints([0.0], [1.0], [1.0]))  # one point, but where is the robot?
    assert graph.commands == [] and 'no odometry received' in graph.warnings()[-1]


def test_a_failing_callback_is_logged_and_the_bridge_keeps_running(monkeypatch):
    graph = Graph()
    graph.executor.spin_for(0.1)
    monkeypatch.setattr(graph.under_test.sdk, 'send_se2_trajectory',
                        raising(ConnectionError('link down')))
    graph.send(graph.plan([[1.0, 1.0], [3.0, 1.0]])[1])
    assert graph.logged('ERROR', 'ConnectionError: link down')
    monkeypatch.undo()
    graph.send(graph.plan([[1.0, 1.0], [3.0, 1.0]])[1])
    assert len(graph.commands) == 1


def test_keep_out_zone_parameter_parsing():
    zones = parse_keep_out_zones(' 0 0 1 1 ; 2 2 3 4 ;', 0.1)
    assert len(zones) == 2 and zones[1].margin == 0.1
    assert zones[1].contains([[2.5, 3.0]])[0] and not zones[1].contains([[0.5, 3.0]])[0]
    assert parse_keep_out_zones('', 0.1) == []
    with pytest.raises(ValueError, match=r'keep_out_zones\[0\]'):
        parse_keep_out_zones('0 0 1', 0.1)
    with pytest.raises(ValueError, match='x_min < x_max'):
        Graph(keep_out_zones='1 0 0 1')


class RecordingSdk:
    """A RobotSdk double standing in for bosdyn: records the calls the bridge makes."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        def call(*args):
            self.calls.append(name)
            if name == 'acquire_lease':
                return LeaseInfo('body', 'test', (1,))
            if name == 'time_sync':
                return ClockSkew(0.25, 0.01)
            if name == 'send_se2_trajectory':
                return CommandResult(True, 7, 'accepted')
            if name == 'robot_state':
                raise ValueError('no state yet')
            return None
        return call


def test_a_real_spot_sdk_is_selectable_and_brought_up_in_spots_order(monkeypatch):
    from hilbert_coverage_ros.robots.spot import bosdyn_sdk
    sdk = RecordingSdk()
    seen = {}

    def connect(hostname, username, password, config, zones):
        seen.update(hostname=hostname, username=username, v_max=config.v_max)
        return sdk

    monkeypatch.setattr(bosdyn_sdk.BosdynSdk, 'connect', connect)
    monkeypatch.setenv('BOSDYN_CLIENT_USERNAME', 'operator')
    monkeypatch.setenv('BOSDYN_CLIENT_PASSWORD', 'secret')
    graph = Graph(sdk='bosdyn', robot_hostname='192.168.80.3')
    assert seen == {'hostname': '192.168.80.3', 'username': 'operator', 'v_max': 1.0}
    assert sdk.calls[:4] == ['estop_check_in', 'acquire_lease', 'power_on', 'time_sync']
    graph.executor.spin_for(0.1)
    graph.send(graph.plan([[1.0, 1.0], [3.0, 1.0]])[1], seconds=1.0)
    assert 'send_se2_trajectory' in sdk.calls and 'update' in sdk.calls
    assert sdk.calls.count('keep_lease_alive') >= 1 and sdk.calls.count('estop_check_in') >= 2
    assert graph.commands == []  # nothing goes to the simulator topic
    assert graph.statuses()['spot_bridge/time_sync']['values']['offset_s'] == '0.25'


def test_a_real_spot_needs_a_hostname_and_credentials(monkeypatch):
    with pytest.raises(ValueError, match='robot_hostname'):
        Graph(sdk='bosdyn')
    monkeypatch.delenv('BOSDYN_CLIENT_USERNAME', raising=False)
    with pytest.raises(ValueError, match='BOSDYN_CLIENT_USERNAME'):
        Graph(sdk='bosdyn', robot_hostname='spot')
    with pytest.raises(ValueError, match='sdk must be one of'):
        Graph(sdk='grpc')


def test_main_runs_the_node_under_rclpy(run_main):
    calls, code = run_main(node_module)
    assert calls == [(node_module.SpotBridgeNode, 'spot_bridge')] and code == 2


def swarm_poses(graph, *others):
    """
    Publish /swarm/poses now and every 0.2 s after, as the monitor does.

    robot_0 (the bridge's own robot) at (1, 1), then `others`; `None` stops the stream (a silent
    monitor).
    """
    graph.others_xy = None if others == (None,) else others
    publish_swarm_poses(graph)


def publish_swarm_poses(graph):
    if graph.others_xy is None:
        return
    now = graph.executor.now_ns
    poses = [conversions.pose_stamped(x, y, 0.0, 'map', now)
             for x, y in [(1.0, 1.0), *graph.others_xy]]
    graph.poses.publish(msgs.make('nav_msgs/msg/Path', header=conversions.header(now, 'map'),
                                  poses=poses))


def keep_apart_graph(**overrides):
    graph = Graph(**overrides)
    graph.poses = graph.probe.create_publisher(msgs.Path, '/swarm/poses', 10)
    graph.others_xy = None
    graph.probe.create_timer(0.2, lambda: publish_swarm_poses(graph))
    return graph


def test_poses_age_out_when_the_monitor_falls_silent():
    graph = keep_apart_graph()
    graph.executor.spin_for(0.1)
    swarm_poses(graph, (2.4, 1.0))  # robot_1 stands 1.4 m ahead on the way
    graph.send(graph.plan([[1.0, 1.0], [5.0, 1.0]])[1])
    graph.executor.spin_for(0.5)
    assert graph.commands == []  # held
    swarm_poses(graph, None)  # the monitor dies: its last poses must not hold the robot forever
    graph.executor.spin_for(1.5)  # past max_pose_age_s (1.0 s)
    assert len(graph.commands) == 1 and graph.stops() == []
    assert graph.statuses()['spot_bridge/separation']['values']['robots_seen'] == '0'


def test_a_hold_longer_than_the_setpoint_timeout_drops_the_trajectory():
    graph = keep_apart_graph(setpoint_timeout_s=1.0)
    graph.executor.spin_for(0.1)
    swarm_poses(graph, (2.4, 1.0))
    graph.send(graph.plan([[1.0, 1.0], [5.0, 1.0]])[1])
    graph.executor.spin_for(1.5)
    swarm_poses(graph, (2.4, 8.0))  # clear now, but the held trajectory is stale
    graph.executor.spin_for(1.0)
    assert graph.commands == []  # not resumed: the planner re-plans
    assert 'hold dropped' in graph.statuses()['spot_bridge/last_command']['message']


def test_a_trajectory_toward_another_robot_is_held_and_resumed_once_clear():
    graph = keep_apart_graph()
    graph.executor.spin_for(0.1)
    swarm_poses(graph, (2.4, 1.0))  # robot_1 stands 1.4 m ahead on the way
    graph.executor.spin_for(0.05)
    graph.send(graph.plan([[1.0, 1.0], [5.0, 1.0]])[1])
    graph.executor.spin_for(1.0)
    assert graph.commands == []  # held: never sent
    separation = graph.statuses()['spot_bridge/separation']
    assert separation['level'] == 1 and 'holding: robot_1' in separation['message']
    swarm_poses(graph, (2.4, 8.0))  # robot_1 moved off
    graph.executor.spin_for(1.0)
    assert len(graph.commands) == 1 and graph.stops() == []
    resumed = conversions.se2_from_trajectory(graph.commands[0])
    assert np.hypot(resumed.x[0] - 1.0, resumed.y[0] - 1.0) < 0.1  # from where it stands
    assert graph.statuses()['spot_bridge/separation']['message'] == 'clear'
    assert graph.statuses()['spot_bridge/separation']['values']['holds'] == '1'


def test_a_robot_executing_is_stopped_when_another_comes_in_the_way():
    graph = keep_apart_graph()
    graph.executor.spin_for(0.1)
    swarm_poses(graph, (9.0, 9.0))
    graph.send(graph.plan([[1.0, 1.0], [5.0, 1.0]])[1])
    graph.executor.spin_for(0.5)
    assert len(graph.commands) == 1 and graph.stops() == []
    swarm_poses(graph, (2.2, 1.2))  # robot_1 steps in front
    graph.executor.spin_for(0.5)
    assert len(graph.stops()) == 1
    swarm_poses(graph, (1.0, 5.0))
    graph.executor.spin_for(0.5)
    assert len(graph.commands) == 3 and len(graph.stops()) == 1  # sent, stop, resumed


def test_moving_away_stale_poses_and_a_zero_separation_never_hold():
    graph = keep_apart_graph()
    graph.executor.spin_for(0.1)
    swarm_poses(graph, (2.0, 1.0))  # 1 m behind the way west: too close, but moving away
    graph.send(graph.plan([[1.0, 1.0], [-3.0, 1.0]])[1])
    assert len(graph.commands) == 1
    graph.executor.spin_for(2.0)  # the pose goes stale: not a robot there any more
    graph.send(graph.plan([[1.0, 1.0], [5.0, 1.0]])[1])
    assert len(graph.commands) == 2
    off = keep_apart_graph(min_separation_m=0.0)
    off.executor.spin_for(0.1)
    swarm_poses(off, (2.4, 1.0))
    off.send(off.plan([[1.0, 1.0], [5.0, 1.0]])[1])
    assert len(off.commands) == 1
    off.executor.spin_for(1.0)
    assert off.statuses()['spot_bridge/separation']['message'] == 'off'
