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
"""Build script for the monowheel_sim ament_python package (used by colcon and pip)."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'monowheel_sim'

# One 'name = module:function' per executable; `ros2 run monowheel_sim <name>` runs it.
# test/test_packaging.py checks that every entry imports and resolves to a callable.
# Each enters through monowheel_sim.launcher, which imports the tool's module itself, so that
# Ctrl-C is quiet even during the imports (the nodes' modules load rclpy).
console_scripts = [
    'simulate = monowheel_sim.launcher:simulate',
    'analyze = monowheel_sim.launcher:analyze',
    'sim_node = monowheel_sim.launcher:sim_node',
    'controller_node = monowheel_sim.launcher:controller_node',
    'teleop_node = monowheel_sim.launcher:teleop_node',
    'demo = monowheel_sim.launcher:demo',
    'record = monowheel_sim.launcher:record',
    'plot = monowheel_sim.launcher:plot',
    'scene = monowheel_sim.launcher:scene',
]

# What `pip install .` installs: the offline tools (simulate, analyze, plot) run with these.
# No version bounds on what a ROS install provides from its system packages (numpy, scipy,
# PyYAML, matplotlib, Pillow): colcon builds against those. rosbags and mcap come from pip in
# both install paths (package.xml's python3-*-pip keys). test/test_packaging.py checks that
# these agree with package.xml and cover what the tools import.
install_requires = [
    'numpy',
    'scipy',
    'PyYAML',
    'matplotlib',
    'pillow',
    'rosbags>=0.11',
    'mcap>=1.6',
]
# Optional layers: `pip install ".[ros,batch]"`.
extras_require = {
    # ROS 2 Kilted from PyPI wheels (sim_node, controller_node, teleop_node, record, demo).
    'ros': [
        'ros-rclpy[fastrtps]', 'ros-std-msgs', 'ros-geometry-msgs', 'ros-sensor-msgs',
        'ros-nav-msgs', 'ros-rosgraph-msgs', 'ros-std-srvs', 'ros-diagnostic-msgs',
        'ros-visualization-msgs',
    ],
    # ROS 2 Jazzy from PyPI wheels, instead of `ros`.
    'jazzy': [
        'ros-rclpy==7.1.6', 'ros-jazzy-rclpy==7.1.6', 'ros-jazzy-rmw-fastrtps-cpp',
        'ros-jazzy-std-msgs', 'ros-jazzy-geometry-msgs', 'ros-jazzy-sensor-msgs',
        'ros-jazzy-nav-msgs', 'ros-jazzy-rosgraph-msgs', 'ros-jazzy-std-srvs',
        'ros-jazzy-diagnostic-msgs', 'ros-jazzy-visualization-msgs',
    ],
    # The compiled batch integrator (without numba it runs in CPython, much slower).
    'batch': ['numba'],
    # The python-control adapter (monowheel_sim.model.iosystem).
    'control': ['control'],
    # The Gymnasium environments (monowheel_sim.envs).
    'gym': ['gymnasium'],
    # Sweeps and Monte Carlo over a Dask cluster (monowheel_sim.model.distributed).
    'dask': ['distributed'],
    # The test suite and the linters.
    'dev': ['pytest', 'sympy', 'ruff', 'mypy'],
}

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'),
         sorted(glob('config/*.yaml') + glob('config/*.xml'))),
        (os.path.join('share', package_name, 'launch'), sorted(glob('launch/*.launch.py'))),
        (os.path.join('share', package_name, 'urdf'), sorted(glob('urdf/*.urdf'))),
        (os.path.join('share', package_name, 'rviz'), sorted(glob('rviz/*.rviz'))),
        (os.path.join('share', package_name, 'foxglove'), sorted(glob('foxglove/*.json'))),
    ],
    install_requires=['setuptools', *install_requires],
    extras_require=extras_require,
    zip_safe=True,
    maintainer='monowheel_sim developers',
    maintainer_email='monowheel-sim@example.com',
    description='Monowheel vehicle dynamics model, offline simulation tools and ROS 2 nodes.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': console_scripts,
    },
)
