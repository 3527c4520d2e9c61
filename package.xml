<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hilbert_coverage_ros</name>
  <version>0.1.0</version>
  <description>
    Hilbert-curve-guided multi-robot coverage: H-DQN/H-PPO training, per-robot planner nodes,
    TOPP-RA SE(2) trajectories, a Boston Dynamics Spot bridge, an embedded simulation runtime and
    rosbag path-fidelity analysis.
  </description>
  <maintainer email="maintainers@hilbert-coverage.invalid">hilbert_coverage_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS 2 Jazzy packages (rosdep resolves them to ros-jazzy-*): rclpy, the graph's messages. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <!-- Keys of rosdistro's rosdep/python.yaml (checked in its 2025 version); Ubuntu 24.04's
       packages meet the floors of requirements.txt. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!--
    Pip-only runtime dependencies, installed by the README's step
    `pip install -r requirements.txt` (pinned there): torch (CPU wheel), toppra, rosbags, mcap,
    gymnasium, pettingzoo, safetensors, tensorboard. None has a rosdep key to declare here:
    python3-pytorch-pip is an alias marked migrate_eol_2025_04_30 in python.yaml;
    python3-rosbags-pip was added in 2023 (ros/rosdistro#37795) but is absent from the 2025
    python.yaml; the others have none. The [spot] extra's bosdyn-client is optional at
    run time (python3-bosdyn-client-pip, declared below for the tests).
  -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-mypy</test_depend>
  <test_depend>python3-bosdyn-client-pip</test_depend>
  <!--
    Pip-only test dependencies, from `pip install -r requirements-test.txt`: ruff,
    hilbertcurve, numpy-hilbert-curve (independent Hilbert oracles), and flake8 4 with the
    plugins ament_flake8 runs (PyPI's ament-lint-flake8 needs flake8 4; on apt Jazzy,
    ament_flake8 brings Ubuntu's flake8 and plugins). No rosdep keys exist for the first three.
  -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
