"""Command-line tools built on the model core (no ROS import unless a tool says so)."""
