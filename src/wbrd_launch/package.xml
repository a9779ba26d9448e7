<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wbrd_launch</name>
  <version>0.1.0</version>
  <description>The WBRD graph launcher: graph plan (node table, command lines), option parsing, process supervisor, the launcher side of the nodes' lifeline.</description>
  <maintainer email="wbrd@example.org">WBRD developers</maintainer>
  <license>Apache-2.0</license>

  <!-- wbrd_common: contract (node table names, namespace), config (config_dir, params
       files), scenarios (the one scenario lookup), lifeline (its environment names).
       The node packages are started as processes (ros2 run / their installed
       executables), never imported. -->
  <exec_depend>wbrd_common</exec_depend>
  <exec_depend>wbrd_control</exec_depend>
  <exec_depend>wbrd_sim</exec_depend>
  <exec_depend>wbrd_vision</exec_depend>
  <exec_depend>wbrd_bridge</exec_depend>
  <exec_depend>wbrd_bag</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
