# Copyright 2026 monowheel_sim developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""The ``main`` of a long-running node, written once (ros2/examples' pattern).

Initialise rclpy, build the node, spin until Ctrl-C or SIGTERM, and shut down without a
traceback; an invalid parameter stops start-up with one FATAL line naming it and status 2.
"""

from __future__ import annotations

from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from ..model import ParameterError

__all__ = ['spin_node']


def spin_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """Run the node ``factory()`` builds; return the exit status (0, or 2: invalid parameter)."""
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterError as exc:
        rclpy.logging.get_logger(name).fatal(f'invalid parameter: {exc}')
        status = 2
    except Exception:
        # A signal shuts the context down at any moment; a callback that was publishing then
        # fails with an RCLError. That is a normal shutdown, anything else is a bug.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status
