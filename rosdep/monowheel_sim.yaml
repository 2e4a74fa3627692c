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
#
# rosdep keys of monowheel_sim that ros/rosdistro's rosdep/python.yaml does not define (checked
# at rosdistro 8468e88, 2026-08-22). Register this file as a rosdep source once per machine:
#   echo "yaml file://$(realpath rosdep/monowheel_sim.yaml)" | \
#       sudo tee /etc/ros/rosdep/sources.list.d/50-monowheel-sim.list && rosdep update
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
  osx:
    pip:
      packages: [mcap]
# python-control (https://python-control.readthedocs.io), for monowheel_sim.model.iosystem
# and its tests: on PyPI as `control`; rosdistro has no key for it.
python3-control-pip:
  debian:
    pip:
      packages: [control]
  ubuntu:
    pip:
      packages: [control]
  osx:
    pip:
      packages: [control]
# mcap-ros2-support (the mcap library's ROS 2 decoder), for test_demo's schema check: on PyPI
# only; rosdistro has no key for it.
python3-mcap-ros2-support-pip:
  debian:
    pip:
      packages: [mcap-ros2-support]
  ubuntu:
    pip:
      packages: [mcap-ros2-support]
  osx:
    pip:
      packages: [mcap-ros2-support]
# Gymnasium (https://gymnasium.farama.org), for monowheel_sim.envs and its tests: on PyPI;
# rosdistro has no key for it.
python3-gymnasium-pip:
  debian:
    pip:
      packages: [gymnasium]
  ubuntu:
    pip:
      packages: [gymnasium]
  osx:
    pip:
      packages: [gymnasium]
# Dask distributed (https://distributed.dask.org), for monowheel_sim.model.distributed (the
# [dask] extra) and its tests: on PyPI as `distributed` (it brings dask).
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
  osx:
    pip:
      packages: [distributed]
