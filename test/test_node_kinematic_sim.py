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

"""The kinematic simulator on SimNode: topics, frames, rate, tracking, stop, drift, rejections."""

from hilbert_coverage_ros.motion import sampling
from hilbert_coverage_ros.nodes import kinematic_sim as node_module
from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimNode
from hilbert_coverage_ros.runtime import conversions, msgs
from node_harness import NodeGraph, raising
import numpy as np
import pytest


class Graph(NodeGraph):
    """A simulator in /robot_0 and a probe that commands it and records odometry."""

    def __init__(self, **overrides):
        super().__init__(KinematicSimNode, 'kinematic_sim', '/robot_0',
                         start_time_ns=5_000_000_000,
                         overrides={'start_x_m': 1.0, 'start_y_m': 3.0, **overrides})
        self.command = self.publisher(msgs.MultiDOFJointTrajectory, 'sdk/se2_trajectory')
        self.odom = self.record(msgs.Odometry, 'odom')
        self.truth = self.record(msgs.Odometry, 'ground_truth')

    def send(self, points, frame_id='odom'):
        traj = sampling.time_parameterize(np.asarray(points, float), v_max=0.8, a_max=0.5,
                                          omega_max=0.9)
        msg = conversions.multi_dof_joint_trajectory(traj.t, traj.x, traj.y, traj.theta, traj.vx,
                                                     traj.vy, traj.omega, self.executor.now_ns,
                                                     frame_id=frame_id)
        self.command.publish(msg)
        return traj

    def pose(self, msg):
        state = conversions.odometry_to_pose(msg)
        return np.array([state.x, state.y])


def test_topics_frames_rate_and_start_pose():
    graph = Graph()
    topics = graph.executor.topic_types()
    assert topics['/robot_0/sdk/se2_trajectory'] == 'trajectory_msgs/msg/MultiDOFJointTrajectory'
    assert topics['/robot_0/odom'] == topics['/robot_0/ground_truth'] == 'nav_msgs/msg/Odometry'
    graph.executor.spin_for(1.0)
    assert len(graph.odom) == 50 and len(graph.truth) == 10  # 50 Hz and 10 Hz
    odom, truth = graph.odom[-1], graph.truth[-1]
    assert (odom.header.frame_id, odom.child_frame_id) == ('odom', 'base_link')
    assert (truth.header.frame_id, truth.child_frame_id) == ('map', 'base_link')
    assert np.allclose(graph.pose(odom), [1.0, 3.0]) and np.allclose(graph.pose(truth), [1.0, 3.0])
    assert conversions.time_to_ns(odom.header.stamp) == graph.executor.now_ns


def test_tracks_a_trajectory_and_reports_body_frame_twist():
    graph = Graph()
    traj = graph.send([[1.0, 3.0], [1.0, 5.0]])  # north: heading +pi/2
    graph.executor.spin_for(traj.duration / 2)
    state = conversions.odometry_to_pose(graph.odom[-1])
    assert state.vx > 0.3 and abs(state.vy) < 0.05  # forward in the body frame
    graph.executor.spin_for(traj.duration / 2 + 2.0)
    assert np.allclose(graph.pose(graph.truth[-1]), [1.0, 5.0], atol=0.05)
    assert np.allclose(graph.pose(graph.odom[-1]), [1.0, 5.0], atol=0.05)


def test_an_empty_trajectory_stops_the_robot():
    graph = Graph()
    graph.send([[1.0, 3.0], [9.0, 3.0]])
    graph.executor.spin_for(4.0)
    graph.command.publish(msgs.make('trajectory_msgs/msg/MultiDOFJointTrajectory',
                                    header=conversions.header(graph.executor.now_ns, 'odom')))
    graph.executor.spin_for(3.0)
    stopped_at = graph.pose(graph.truth[-1])
    graph.executor.spin_for(2.0)
    assert np.allclose(graph.pose(graph.truth[-1]), stopped_at)
    assert stopped_at[0] < 8.0


def test_drift_separates_odometry_from_ground_truth():
    graph = Graph(odom_scale_drift=0.05, odom_heading_drift=0.02, seed=4)
    traj = graph.send([[1.0, 3.0], [7.0, 3.0]])
    graph.executor.spin_for(traj.duration + 1.0)
    gap = np.linalg.norm(graph.pose(graph.odom[-1]) - graph.pose(graph.truth[-1]))
    assert gap > 0.01


def test_bad_commands_are_refused_with_a_warning_and_the_robot_stays():
    graph = Graph()
    graph.send([[1.0, 3.0], [5.0, 3.0]], frame_id='map')  # Spot takes 'odom' or 'vision'
    nan = conversions.multi_dof_joint_trajectory([0.0, 1.0], [1.0, 2.0], [3.0, 3.0], [0.0, 0.0],
                                                 [0.0, 0.0], [0.0, 0.0], [0.0, 0.0],
                                                 graph.executor.now_ns, frame_id='odom')
    nan.points[1].transforms[0].translation.x = float('nan')
    graph.command.publish(nan)
    graph.executor.spin_for(2.0)
    assert graph.warned('frame', 'non-finite')
    assert np.allclose(graph.pose(graph.truth[-1]), [1.0, 3.0])


def test_the_robot_guards_its_own_keep_out_zones():
    graph = Graph(keep_out_zones='3.0 2.0 4.0 4.0; 20 20 21 21', keep_out_margin_m=0.2)
    zone = graph.under_test.spot.zones[0]
    assert len(graph.under_test.spot.zones) == 2 and zone.margin == 0.2
    graph.send([[1.0, 3.0], [7.0, 3.0]])  # straight through the first zone
    one_point = conversions.multi_dof_joint_trajectory(
        [0.0], [7.0], [3.0], [0.0], [0.0], [0.0], [0.0], graph.executor.now_ns, frame_id='odom')
    graph.command.publish(one_point)  # a lunge across it
    graph.executor.spin_for(6.0)
    assert graph.warned('keep-out zone', 'keep-out zone')
    truth = np.array([graph.pose(m) for m in graph.truth])
    assert not zone.contains(truth).any() and np.allclose(truth[-1], [1.0, 3.0])


def test_a_failing_step_is_logged_and_the_simulator_keeps_running(monkeypatch):
    graph = Graph()
    monkeypatch.setattr(graph.under_test.spot, 'step', raising(RuntimeError('integrator')))
    graph.executor.spin_for(0.1)
    # The first tick only starts the model's clock (no step): its odometry goes out.
    assert len(graph.odom) == 1 and len(graph.log('ERROR')) == 4
    monkeypatch.undo()
    graph.executor.spin_for(0.1)
    # The steps that failed are made up: one state per 20 ms of sim time, none missing.
    stamps = [conversions.odometry_to_pose(m).stamp_ns for m in graph.odom]
    assert stamps == [5_020_000_000 + 20_000_000 * k for k in range(10)]


def test_a_late_timer_call_makes_up_every_missed_step():
    # rcl skips missed timer periods; a busy process under a sim clock sees /clock in bursts.
    graph = Graph()
    graph.under_test.step()
    graph.executor.now_ns += 100_000_000  # one call 5 periods late
    graph.under_test.step()
    graph.executor.spin_for(0.0)  # deliver (the timers due meanwhile find nothing to do)
    stamps = [conversions.odometry_to_pose(m).stamp_ns for m in graph.odom]
    assert stamps == [5_000_000_000 + 20_000_000 * k for k in range(6)]
    assert len(graph.truth) == 1  # every 5th state


def test_the_first_tick_starts_the_model_clock_wherever_sim_time_begins(monkeypatch):
    # Under sim time a node starts at 0 and /clock may begin much later, with one timer call
    # there (rclpy skips missed periods): the model must not integrate over the gap.
    graph = Graph()
    steps = []
    monkeypatch.setattr(graph.under_test.spot, 'step', steps.append)
    graph.executor.now_ns = 1000 * 1_000_000_000
    graph.under_test.step()
    graph.executor.now_ns += 20_000_000
    graph.under_test.step()
    assert steps == [pytest.approx(0.02)]  # one step of one period, none over the gap
    assert graph.under_test.spot.now == pytest.approx(1000.02)


def test_ground_truth_rate_is_a_parameter():
    graph = Graph(ground_truth_every=1, rate_hz=20.0)
    graph.executor.spin_for(1.0)
    assert len(graph.odom) == len(graph.truth) == 20


def test_bad_parameters_fail_at_start_up():
    with pytest.raises(ValueError, match='rate_hz'):
        Graph(rate_hz=0.0)
    with pytest.raises(ValueError, match='ground_truth_every'):
        Graph(ground_truth_every=0)
    with pytest.raises(ValueError, match='v_max'):
        Graph(v_max_mps=-1.0)
    with pytest.raises(ValueError, match=r'keep_out_zones\[0\]'):
        Graph(keep_out_zones='1 2 3')
    with pytest.raises(ValueError, match='lies in keep-out zone keep_out_0'):
        Graph(keep_out_zones='0 2 2 4')  # the robot starts at (1, 3)


def test_main_runs_the_node_under_rclpy(run_main):
    calls, code = run_main(node_module)
    assert calls == [(node_module.KinematicSimNode, 'kinematic_sim')] and code == 2
