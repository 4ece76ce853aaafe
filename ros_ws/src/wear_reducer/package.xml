<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wear_reducer</name>
  <version>0.1.0</version>
  <description>ROS 2 nodes of the wear-reducer digital twin (recorder, message conversions; simulation, wear and analysis nodes over sim_core).</description>
  <maintainer email="team@example.invalid">wear-reducer team</maintainer>
  <license>MIT</license>

  <!-- ROS packages the Python code imports (tests/ros/test_package_layout.py checks that
       every one is listed). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>wear_reducer_interfaces</exec_depend>
  <!-- launch/twin.launch.py only (ros2 launch; neither is on PyPI, so not installed here). -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Python libraries that have rosdep keys. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <!-- Python dependencies without a rosdep key, installed with pip (REP 149: exec_depend
       names rosdep keys only, so they are documented here; versions pinned in the files named).
       One line each, "pip: <import name> <distribution and pin> (<where>)":
       pip: sim_core   wear-reducer, the repository root (pip install -e .; pyproject.toml): the physics, analysis, figures
       pip: mcap       mcap==1.6.0 (ros_ws/requirements-ros.txt): recorder_node, replay
       pip: mcap_ros2  mcap-ros2-support==0.6.0 (ros_ws/requirements-ros.txt): replay, rerun_sink
       pip: rerun      rerun-sdk==0.41.0 (ros_ws/requirements-ros.txt): rerun_sink, the .rrd of a run
       pip: rich       rich==15.0.0 (pyproject.toml): the twin's progress display
       scripts/setup.sh installs all of them. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
