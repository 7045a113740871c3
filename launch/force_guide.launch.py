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

"""
The robot's launch: the CAN bridge and the force guide as two processes.

ros2 launch azimut_force_guide force_guide.launch.py can_interface:=can0 \
        params_file:=/path/to/params.yaml auto_enable:=false
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'azimut_force_guide'


def generate_launch_description() -> LaunchDescription:
    """Bridge + force guide, sharing one params file; interface and auto-enable as arguments."""
    params_file = LaunchConfiguration('params_file')
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                'params_file',
                default_value=PathJoinSubstitution(
                    [FindPackageShare(PACKAGE), 'config', 'azimut3.yaml']
                ),
                description='ROS 2 parameters file for both nodes',
            ),
            DeclareLaunchArgument(
                'can_interface',
                default_value='can0',
                description='SocketCAN interface of the robot',
            ),
            DeclareLaunchArgument(
                'auto_enable', default_value='false', description='start the force guide enabled'
            ),
            Node(
                package=PACKAGE,
                executable='can_bridge',
                name='can_bridge',
                parameters=[params_file, {'can_interface': LaunchConfiguration('can_interface')}],
                output='screen',
            ),
            Node(
                package=PACKAGE,
                executable='force_guide',
                name='force_guide',
                parameters=[params_file, {'auto_enable': LaunchConfiguration('auto_enable')}],
                output='screen',
            ),
        ]
    )
