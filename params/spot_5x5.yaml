# The paper's Spot experiment (Sec. VI) as ROS 2 parameters (--params-file format): one Spot
# covering 10 m x 10 m as a 5 x 5 grid of 2 m cells, v_max 0.8 m/s, omega_max 0.9 rad/s
# (0.8-1.0), a_max 0.5 m/s^2 (0.4-0.6). One section per node, each holding exactly the fields of
# that node's parameters dataclass (test/test_params_files.py checks it). The robot runs in
# namespace /robot_0, starting at the centre of cell (0, 0).
# Frames (REP 105): map (cells, plans, coverage), odom (odometry, Spot commands; it coincides
# with map at start in simulation), base_link.

/**/planner:
  ros__parameters:
    # The map: keep these equal to coverage_monitor's (the test checks it).
    map_yaml: ''                  # nav2 map_server YAML; '' generates the map below
    map_width_cells: 5
    map_height_cells: 5
    map_obstacle_density: 0.0     # the lab floor: no obstacles
    map_reward_zones: 0
    map_seed: 0
    map_cell_size_m: 2.0          # m, a Spot-sized cell (the paper's hardware grid)
    map_min_free_fraction: 0.5    # a finer map_yaml is coarsened to map_cell_size_m cells:
    map_robot_radius_m: 0.35      # coverable when this free and its centre this far from
    map_speck_area_m2: 0.01       # walls (core/coarsen.py); specks are noise
    map_origin_x_m: 0.0
    map_origin_y_m: 0.0
    keep_out_zones: ''            # map frame, the bridge's format and string: their
    keep_out_margin_m: 0.3        # cells are not coverage targets (swarm --keep-out)
    keep_out_mask: ''             # nav2 keepout filter mask YAML (swarm --keepout-mask)
    policy: 'hppo_dir_give_way'   # shipped policy (policies/<name>.*) or 'baseline:<name>'
    policy_seed: 0
    horizon_cells: 24             # moves per plan: the whole 25-cell tour at once
    stall_steps: 3                # policy steps without a new cell before the BFS detour
    replan_period_s: 5.0
    settle_radius_m: 0.2
    stop_speed_mps: 0.05
    stop_turn_rate_rps: 0.05      # turning faster than this is progress on the plan
    use_shared_coverage: true     # read /coverage/map
    odom_frame: 'odom'
    map_frame: 'map'
    max_odom_age_s: 0.5
    keep_apart: true              # avoid other robots' cells and reservations (/swarm/poses)
    reserve_moves: 3              # moves of another robot's plan that count as reserved
    deadlock_timeout_s: 10.0      # s without a possible plan before lower indices give way
    max_pose_age_s: 1.0           # s, older poses of other robots are ignored
    clearance_m: 1.5              # m, also block cells this near another robot (2 m cells: none)
    entry_margin_m: 0.1           # m, a new cell counts once this far inside it (hysteresis)

/**/trajectory:
  ros__parameters:
    v_max_mps: 0.8                # the paper's hardware limits (Sec. V, VI)
    a_max_mps2: 0.5
    omega_max_radps: 0.9
    alpha_max_radps2: 2.0
    sample_period_s: 0.1          # s, setpoint spacing: Spot interpolates between them
    method: 'toppra'              # or 'forward_backward' (the paper's pass)
    corner: 'stop'                # turn in place at corners; 'fillet' rounds them
    fillet_radius_m: 0.5
    heading_step_deg: 30.0        # deg: turns as 30-degree rest-to-rest steps (Sec. VI)
    linear_step_m: 0.0            # m, > 0: rest-to-rest steps (paper: 0.25); 0: continuous
    frame_id: 'map'
    max_waypoints_age_s: 1.0

/**/spot_bridge:
  ros__parameters:
    sdk: 'sim'                    # 'bosdyn' drives a real Spot (pip extra [spot])
    robot_hostname: ''            # bosdyn: Spot's address; credentials from BOSDYN_CLIENT_*
    trajectory_frame: 'map'
    command_frame: 'odom'
    odom_frame: 'odom'
    max_speed_mps: 1.0            # safety caps above the trajectory limits
    max_turn_rate_radps: 1.2
    max_start_offset_m: 0.5       # m, refuse trajectories that start farther from the robot
    keep_out_zones: ''            # 'x_min y_min x_max y_max; ...' in metres
    keep_out_margin_m: 0.3
    keep_out_mask: ''             # the same mask file for every node
    setpoint_timeout_s: 2.0
    odom_timeout_s: 0.5
    control_period_s: 0.1
    time_sync_period_s: 5.0
    lease_keepalive_period_s: 1.0
    estop_keepalive_period_s: 0.5
    status_period_s: 1.0
    min_separation_m: 1.5         # m centre to centre: hold when the way ahead comes closer
    separation_lookahead_s: 2.0   # s of setpoints ahead checked against the other robots
    max_pose_age_s: 1.0           # s, older /swarm/poses entries are ignored

/**/kinematic_sim:
  ros__parameters:
    start_x_m: 1.0                # the orchestrator places each robot on its start cell
    start_y_m: 1.0
    start_theta_rad: 0.0
    rate_hz: 50.0
    ground_truth_every: 5        # ground truth at 10 Hz
    odom_frame: 'odom'
    base_frame: 'base_link'
    world_frame: 'map'
    v_max_mps: 1.6                # Spot's own limits (the kinematic model's defaults)
    a_max_mps2: 1.0
    omega_max_radps: 1.5
    alpha_max_radps2: 3.0
    kp_position_per_s: 2.0
    kp_heading_per_s: 2.0
    odom_position_noise_m: 0.005  # a little odometry noise and drift, as on hardware
    odom_heading_noise_rad: 0.002
    odom_scale_drift: 0.0001       # about 0.25 % scale error after 10 min
    odom_heading_drift: 0.000002   # about 0.01 rad heading error after 10 min
    seed: 0
    keep_out_zones: ''            # the robot's own no-go rectangles: give it the bridge's
    keep_out_margin_m: 0.3
    keep_out_mask: ''             # the same mask file for every node

/coverage_monitor:
  ros__parameters:
    map_yaml: ''
    map_width_cells: 5
    map_height_cells: 5
    map_obstacle_density: 0.0
    map_reward_zones: 0
    map_seed: 0
    map_cell_size_m: 2.0
    map_min_free_fraction: 0.5
    map_robot_radius_m: 0.35
    map_speck_area_m2: 0.01
    map_origin_x_m: 0.0
    map_origin_y_m: 0.0
    keep_out_zones: ''
    keep_out_margin_m: 0.3
    keep_out_mask: ''             # the same mask file for every node
    robots: 1
    robot_prefix: 'robot_'
    publish_period_s: 1.0
    odom_frame: 'odom'
    max_odom_age_s: 0.5
    map_frame: 'map'
    poses_period_s: 0.2           # s, /swarm/poses: every robot's latest pose (keep-apart)
    unreachable_after_s: 2.0      # s without odometry: unreachable in /coverage/stats
    odom_history: 0               # 0: odometry best effort; N: reliable keep-last N (--hosts)
    lost_after_s: 30.0            # s without odometry: lost, its cells left to the others
    entry_margin_m: 0.1           # m, a new cell counts once this far inside it (hysteresis)
