"""ROS 2 nodes of monowheel_sim (rclpy); the model core they run is :mod:`monowheel_sim.model`."""
