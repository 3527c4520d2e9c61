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

"""The trajectory node on SimNode: topics, frames, limits, rejected messages, failing callbacks."""

import dataclasses

from hilbert_coverage_ros.motion import sampling
from hilbert_coverage_ros.nodes import trajectory as node_module
from hilbert_coverage_ros.nodes.trajectory import TrajectoryNode, TrajectoryParams
from hilbert_coverage_ros.runtime import conversions, msgs
from node_harness import NodeGraph, raising
import numpy as np
import pytest

LIMITS = {'v_max_mps': 0.8, 'a_max_mps2': 0.5, 'omega_max_radps': 0.9}


class Graph(NodeGraph):
    """A trajectory node in /robot_0 and a probe node that feeds it and records its output."""

    def __init__(self, **overrides):
        super().__init__(TrajectoryNode, 'trajectory', '/robot_0', start_time_ns=10_000_000_000,
                         overrides=overrides)
        self.waypoints = self.publisher(msgs.Path, 'waypoints')
        self.trajectories = self.record(msgs.MultiDOFJointTrajectory, 'trajectory')
        self.paths = self.record(msgs.Path, 'trajectory_path')

    def send(self, msg):
        self.sent_ns = self.executor.now_ns
        self.waypoints.publish(msg)
        self.executor.spin_for(0.01)

    def plan(self, points, frame_id='map', age_s=0.0):
        stamp = self.executor.now_ns - int(age_s * 1e9)
        return conversions.path_from_points(np.asarray(points, float), frame_id=frame_id,
                                            stamp_ns=stamp)


L_PLAN = [[1.0, 1.0], [3.0, 1.0], [5.0, 1.0], [5.0, 3.0]]


def test_topics_types_and_parameters():
    graph = Graph()
    topics = graph.executor.topic_types()
    assert topics['/robot_0/waypoints'] == 'nav_msgs/msg/Path'
    assert topics['/robot_0/trajectory'] == 'trajectory_msgs/msg/MultiDOFJointTrajectory'
    assert topics['/robot_0/trajectory_path'] == 'nav_msgs/msg/Path'
    declared = {f.name for f in dataclasses.fields(TrajectoryParams)}
    assert all(graph.node.has_parameter(name) for name in declared)
    assert graph.node.get_parameter('v_max_mps').value == TrajectoryParams.v_max_mps


def test_setpoints_follow_the_plan_within_the_limits():
    graph = Graph(**LIMITS)
    graph.send(graph.plan(L_PLAN))
    assert len(graph.trajectories) == 1 and len(graph.paths) == 1
    traj = graph.trajectories[0]
    assert traj.header.frame_id == 'map'
    assert conversions.time_to_ns(traj.header.stamp) == graph.sent_ns  # reference time: arrival
    sp = conversions.se2_from_trajectory(traj)
    assert sp.t[0] == 0.0 and np.all(np.diff(sp.t) > 0)
    assert (sp.x[0], sp.y[0]) == pytest.approx((1.0, 1.0))
    assert (sp.x[-1], sp.y[-1]) == pytest.approx((5.0, 3.0))
    speed = np.hypot(sp.vx, sp.vy)
    assert speed.max() <= LIMITS['v_max_mps'] + 1e-6 and speed.max() > 0.5
    assert np.abs(sp.omega).max() <= LIMITS['omega_max_radps'] + 1e-6
    # Position differences agree with the limits too (not just the reported velocities).
    step = np.hypot(np.diff(sp.x), np.diff(sp.y)) / np.diff(sp.t)
    assert step.max() <= LIMITS['v_max_mps'] * 1.01
    accel = np.abs(np.diff(speed)) / np.diff(sp.t)
    assert accel.max() <= LIMITS['a_max_mps2'] * 1.05
    assert speed[0] == 0.0 and speed[-1] == 0.0
    # trajectory_path carries the same samples.
    points, frame_id, _ = conversions.points_from_path(graph.paths[0])
    assert frame_id == 'map' and np.allclose(points, np.column_stack([sp.x, sp.y]))
    assert graph.warnings() == []


def test_tighter_limits_give_a_slower_trajectory():
    fast, slow = Graph(**LIMITS), Graph(v_max_mps=0.4, a_max_mps2=0.4, omega_max_radps=0.8)
    for graph in (fast, slow):
        graph.send(graph.plan(L_PLAN))
    t_fast = conversions.se2_from_trajectory(fast.trajectories[0]).t[-1]
    sp = conversions.se2_from_trajectory(slow.trajectories[0])
    assert sp.t[-1] > t_fast
    assert np.hypot(sp.vx, sp.vy).max() <= 0.4 + 1e-6


def test_heading_steps_turn_in_rest_to_rest_pieces_of_at_most_30_degrees():
    """heading_step_deg 30 (the paper's hardware): the 90-degree corner takes 3 pieces."""
    continuous, stepped = Graph(**LIMITS), Graph(**LIMITS, heading_step_deg=30.0)
    for graph in (continuous, stepped):
        graph.send(graph.plan(L_PLAN))
    sp_c = conversions.se2_from_trajectory(continuous.trajectories[0])
    sp = conversions.se2_from_trajectory(stepped.trajectories[0])
    alpha = TrajectoryParams.alpha_max_radps2
    # The continuous turn reaches omega_max; a 30-degree piece from rest to rest cannot.
    assert np.abs(sp_c.omega).max() == pytest.approx(LIMITS['omega_max_radps'])
    assert np.abs(sp.omega).max() <= np.sqrt(alpha * np.radians(30.0)) * (1 + 1e-6)
    assert sp.t[-1] > sp_c.t[-1]
    assert sp.theta[-1] == pytest.approx(sp_c.theta[-1]) == pytest.approx(np.pi / 2)
    assert np.all(np.diff(sp.t) > 0) and stepped.warnings() == []


def test_bad_waypoints_are_rejected_with_a_warning_and_never_published():
    graph = Graph()
    graph.send(msgs.make('nav_msgs/msg/Path',
                         header=conversions.header(graph.executor.now_ns, 'map')))
    graph.send(graph.plan(L_PLAN, frame_id='odom'))
    graph.send(graph.plan(L_PLAN, age_s=5.0))
    graph.send(graph.plan([[1.0, 1.0]]))
    nan_plan = graph.plan(L_PLAN)
    nan_plan.poses[1].pose.position.x = float('nan')
    graph.send(nan_plan)
    assert graph.trajectories == [] and graph.paths == []
    warnings = graph.warnings()
    assert len(warnings) == 5
    assert 'a plan needs at least 2' in warnings[0]
    assert "frame_id 'odom'" in warnings[1]
    assert 'stale' in warnings[2]
    assert 'non-finite' in warnings[4]
    graph.send(graph.plan(L_PLAN))  # and a good plan still goes through
    assert len(graph.trajectories) == 1


def test_a_failing_callback_is_logged_and_the_node_keeps_running(monkeypatch):
    graph = Graph()
    monkeypatch.setattr(sampling, 'time_parameterize', raising(RuntimeError('solver crashed')))
    graph.send(graph.plan(L_PLAN))
    errors = graph.log('ERROR')
    assert len(errors) == 1 and 'RuntimeError: solver crashed' in errors[0]
    assert graph.trajectories == []
    monkeypatch.undo()
    graph.send(graph.plan(L_PLAN))
    assert len(graph.trajectories) == 1


def test_impossible_limits_fail_at_start_up():
    with pytest.raises(ValueError, match='v_max'):
        Graph(v_max_mps=-1.0)
    with pytest.raises(ValueError, match='heading_step_deg'):
        Graph(heading_step_deg=-30.0)
    with pytest.raises(ValueError, match="needs corner 'stop'"):
        Graph(heading_step_deg=30.0, corner='fillet')


def test_main_runs_the_node_under_rclpy(run_main):
    calls, code = run_main(node_module)
    assert calls == [(node_module.TrajectoryNode, 'trajectory')] and code == 2
