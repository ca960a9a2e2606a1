<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>reentry_advisory</name>
  <version>0.1.0</version>
  <description>Live cockpit stability advisory for the GHAME re-entry: thin rclpy nodes over the reentry_gms core library.</description>
  <maintainer email="dev@reentry-advisory.invalid">Reentry advisory developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages the nodes, recorders, launcher and launch file import -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>reentry_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- Python libraries with rosdep keys (the reentry_gms core: numpy, scipy, PyYAML; bag
       compression: zstandard) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <!-- the Foxglove bridge's WebSocket relay (foxglove_relay.py) -->
  <exec_depend>python3-tornado</exec_depend>
  <!-- No rosdep key (pip only; pinned in requirements/lock.txt, installed by make setup):
       reentry_gms (this repository's src/), mcap, mcap-ros2-support, rosbags, rerun-sdk,
       foxglove-sdk. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>launch_testing</test_depend>
  <!-- tests/ros/test_ros2_cli.py: ros2 run / launch / param / topic / service / interface -->
  <test_depend>ros2cli</test_depend>
  <test_depend>ros2run</test_depend>
  <test_depend>ros2launch</test_depend>
  <test_depend>ros2param</test_depend>
  <test_depend>ros2topic</test_depend>
  <test_depend>ros2service</test_depend>
  <test_depend>ros2interface</test_depend>
  <test_depend>rmw_dds_common</test_depend>
  <test_depend>python3-websocket</test_depend>
  <test_depend>python3-pil</test_depend>
  <!-- Tests, pip only (requirements/lock.txt): pytest-timeout, playwright (browser tests). -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
