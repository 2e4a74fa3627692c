# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""monowheel_sim: a ROS 2 simulator of a monowheel vehicle (Deliu & Deliu 2009, corrected).

The physics lives in :mod:`monowheel_sim.model`, which never imports ROS; nodes and tools
build on it.
"""

__version__ = '0.1.0'
