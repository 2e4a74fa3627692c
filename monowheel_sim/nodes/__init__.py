# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""ROS 2 nodes of monowheel_sim (rclpy); the model core they run is :mod:`monowheel_sim.model`."""
