<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wbrd_tiva_emu</name>
  <version>0.1.0</version>
  <description>WBRD TM4C1294 emulator: runs the board firmware's ELF (the bytes a lab flashes) under the Unicorn instruction-set emulator with a TM4C1294 register model, UART0 on a pty.</description>
  <maintainer email="wbrd@example.org">WBRD developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-unicorn</exec_depend>
  <exec_depend>wbrd_bridge</exec_depend>
  <exec_depend>wbrd_common</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
