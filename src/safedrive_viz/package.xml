<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>safedrive_viz</name>
  <version>0.1.0</version>
  <description>Image overlays (ImageMarker), 3D track markers (MarkerArray) and the camera
    mount TF of the safedrive graph, for Foxglove and RViz without custom panels.</description>
  <maintainer email="safedrive@example.org">safedrive developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>safedrive_msgs</exec_depend>
  <exec_depend>safedrive_common</exec_depend>
  <exec_depend>safedrive_bag_tools</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
