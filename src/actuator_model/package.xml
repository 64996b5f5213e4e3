<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>actuator_model</name>
  <version>0.1.0</version>
  <description>Neo-Hookean bellows model of the miniature pneumatic bending rubber actuator (Sudani et al. 2018): pressure to angle, inverse, valid range, identification.</description>
  <maintainer email="actuator-team@example.org">Actuator control team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>actuator_ros_utils</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
