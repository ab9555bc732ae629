<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>safedrive_eval</name>
  <version>0.1.0</version>
  <description>Evaluation and replay tools that chain several safedrive stages: the danger
    scenario suite (tracker + danger), the real-data replay (detector, ranging, tracker,
    danger), the ranging, tracker and egomotion evaluations on KITTI. No nodes: deploying a
    node never pulls these in.</description>
  <maintainer email="safedrive@example.org">safedrive developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>safedrive_common</exec_depend>
  <exec_depend>safedrive_bag_tools</exec_depend>
  <exec_depend>safedrive_detect</exec_depend>
  <exec_depend>safedrive_ranging</exec_depend>
  <exec_depend>safedrive_tracker</exec_depend>
  <exec_depend>safedrive_danger</exec_depend>
  <exec_depend>safedrive_egomotion</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-opencv</exec_depend>

  <!-- PyPI names where rosdep has no key (requirements.txt pins them) -->
  <exec_depend>motmetrics</exec_depend>
  <exec_depend>rosbags</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
