<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>monowheel_sim</name>
  <version>0.1.0</version>
  <description>
    Simulation of a monowheel vehicle: the dynamics model, offline simulation tools and ROS 2
    nodes that run the model in closed loop.
  </description>
  <maintainer email="monowheel-sim@example.com">monowheel_sim developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS client library and message packages. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- /tf from sim_node (optional at run time: without it /tf is off, see the node's log). -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <!-- launch/sim.launch.py: launch, the robot description, RViz and ros2 bag record. -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz2</exec_depend>
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>

  <!-- Python libraries (rosdep keys of rosdistro's rosdep/python.yaml; rosbags is on PyPI
       only, hence its -pip key; numba compiles the batch integrator; mcap, the standard MCAP
       reader and writer of the bags, is on PyPI only and its key is defined in this
       package's rosdep/monowheel_sim.yaml, a rosdep source to register, see the README). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-sympy</test_depend>
  <test_depend>python3-control-pip</test_depend>
  <test_depend>python3-gymnasium-pip</test_depend>
  <test_depend>python3-distributed-pip</test_depend>
  <test_depend>python3-mcap-ros2-support-pip</test_depend>
  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>ament_xmllint</test_depend>
  <test_depend>python3-lxml</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <!-- test/test_colcon.py builds a workspace with colcon. -->
  <test_depend>python3-colcon-common-extensions</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
