# Copyright 2026 The azimut_force_guide authors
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

"""ament_python package setup (colcon on the robot, pip -e in the quick start)."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'azimut_force_guide'

setup(
    name=package_name,
    version='0.2.0',
    # Only the package itself: bench/, test/ and tools/ stay out of site-packages.
    packages=find_packages(include=[package_name, package_name + '.*']),
    package_data={package_name: ['data/*.log', 'data/*.json', 'data/*.md']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (
            'share/' + package_name + '/config',
            glob('config/*.dbc') + glob('config/*.yaml') + glob('config/*.xml'),
        ),
        ('share/' + package_name + '/config/courses', glob('config/courses/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    extras_require={
        # Not tests_require: new setuptools ignores it and `colcon test` would run nothing.
        'test': ['pytest', 'hypothesis', 'ruff'],
    },
    zip_safe=True,
    maintainer='azimut_force_guide maintainers',
    maintainer_email='azimut-force-guide@example.org',
    description='Force-guide the AZIMUT-3 robot by pushing it (ROS 2 Jazzy).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'can_bridge = azimut_force_guide.entry_points:can_bridge',
            'force_guide = azimut_force_guide.entry_points:force_guide',
            'bringup = azimut_force_guide.entry_points:bringup',
            'simulator = azimut_force_guide.entry_points:simulator',
        ],
    },
)
