<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>safedrive_bag_tools</name>
  <version>0.1.0</version>
  <description>KITTI raw to MCAP converter, bag player and recorder.</description>
  <maintainer email="safedrive@example.org">safedrive developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>safedrive_msgs</exec_depend>
  <exec_depend>safedrive_common</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- /tf_static of converted bags; the player imports each bag type's package -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <!-- declared imports (test/test_package_deps.py); PyPI names where rosdep has no key -->
  <exec_depend>rosbags</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>mcap</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>rosbags</test_depend>
  <test_depend>safedrive_ranging</test_depend>
  <test_depend>std_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
