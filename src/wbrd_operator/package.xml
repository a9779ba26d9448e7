<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wbrd_operator</name>
  <version>0.1.0</version>
  <description>WBRD operator console (wbrd_ctl): the status of a running graph and the operator's operations (arm, start, stop, e-stop, reset) without the ros2 CLI.</description>
  <maintainer email="wbrd@example.org">WBRD developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>wbrd_interfaces</exec_depend>
  <exec_depend>wbrd_common</exec_depend>
  <exec_depend>wbrd_launch</exec_depend>
  <exec_depend>wbrd_bridge</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
