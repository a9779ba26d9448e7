<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wbrd_lab</name>
  <version>0.1.0</version>
  <description>WBRD lab: everything that drives the controller loop offline (in-process runner, re-drive of a bag, Monte-Carlo statistics, gain tuning).</description>
  <maintainer email="wbrd@example.org">WBRD developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>wbrd_common</exec_depend>
  <exec_depend>wbrd_control</exec_depend>
  <exec_depend>wbrd_vision</exec_depend>
  <exec_depend>wbrd_sim</exec_depend>
  <exec_depend>wbrd_bag</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
