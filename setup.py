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
]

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
    ],
    install_requires=['setuptools'],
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
