# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""Command-line tools built on the model core (no ROS import unless a tool says so)."""
