<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dual_grasp</name>
  <version>0.1.0</version>
  <description>Force- and time-optimal dual-arm unilateral cooperative grasping (Di Leva et al. 2024): planner, admittance control, MuJoCo fake hardware and recorder nodes.</description>
  <maintainer email="dual-grasp@example.com">dual_grasp maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>dual_grasp_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <!-- Python libraries with rosdep keys. casadi, pin (pinocchio), mujoco, mcap,
       mcap-ros2-support, rosbags and ur-analytic-ik have none: install them with
       `pip install -r requirements/python.txt` (README, "Libraries"). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- a C compiler for the planner's compiled kernels (optional: without one they run in CasADi's VM) -->
  <exec_depend>build-essential</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
