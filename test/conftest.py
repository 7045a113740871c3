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

"""What every test shares."""

import multiprocessing

from azimut_force_guide.ros_domain import use_private_domain

# A domain of the session's own before any rclpy context starts: on the robot's PC the tests'
# nodes (force_guide, can_bridge, their services) must never meet the live ones.
use_private_domain()

# ament_flake8 checks files in a multiprocessing pool. Forked from this process, which has run
# rclpy (DDS threads holding locks), a worker can hang for ever on a lock copied while held:
# start workers as fresh interpreters instead.
multiprocessing.set_start_method('spawn', force=True)
