<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>safedrive_bringup</name>
  <version>0.1.0</version>
  <description>Launcher, graph configuration, demo report and benchmark of the safedrive graph.</description>
  <maintainer email="safedrive@example.org">safedrive developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>safedrive_msgs</exec_depend>
  <exec_depend>safedrive_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- graph.yaml runs safedrive-viz; the demo report reuses its labels and colours -->
  <exec_depend>safedrive_viz</exec_depend>
  <!-- demo: H.264 video (report.py), the played bag without the excluded topics -->
  <exec_depend>python3-av</exec_depend>
  <exec_depend>safedrive_bag_tools</exec_depend>

  <!-- declared imports (test/test_package_deps.py); PyPI names where rosdep has no key -->
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rosbags</exec_depend>
  <!-- launch/safedrive.launch.py (ros2 launch) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>safedrive_detect</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
