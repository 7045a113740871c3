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
package.xml, requirements.txt and setup.py say the same thing.

On the robot rosdep installs package.xml's keys from apt; without ROS ./dev installs
requirements.txt from the package index. Each requirement names the rosdep key(s) it stands
for, so a dependency added to one list and not the other fails here.
"""

import re
import xml.etree.ElementTree as ElementTree

import yaml

from .support import ROOT

# The keys of package.xml and what rosdep resolves them to on Ubuntu noble (ROS 2 Jazzy), as
# looked up in ros/rosdistro (rosdep/python.yaml; jazzy/distribution.yaml for ROS packages), or
# in the package's own rosdep.yaml for the keys ros/rosdistro lacks (ROSDEP_OURS): a key
# missing here is one nobody checked.
ROSDEP_NOBLE = {
    'python3-can': 'apt python3-can',
    'python3-cantools-pip': 'pip cantools',
    'python3-numpy': 'apt python3-numpy',
    'python3-scipy': 'apt python3-scipy',
    'python3-yaml': 'apt python3-yaml',
    'python3-matplotlib': 'apt python3-matplotlib',
    'python3-rosbags-pip': 'pip rosbags',
    'python3-pytest': 'apt python3-pytest',
    'python3-hypothesis': 'apt python3-hypothesis',
    'python3-msgpack': 'apt python3-msgpack',
}
# Not in ros/rosdistro's rosdep/python.yaml in the versions looked up (2026-12): rosdep.yaml.
ROSDEP_OURS = {'python3-rosbags-pip'}
ROS_PACKAGES = {
    'ament_python',
    'rclpy',
    'launch_ros',
    'lifecycle_msgs',
    'rcl_interfaces',
    'builtin_interfaces',
    'std_msgs',
    'std_srvs',
    'geometry_msgs',
    'sensor_msgs',
    'nav_msgs',
    'diagnostic_msgs',
    'ament_copyright',
    'ament_flake8',
    'ament_pep257',
}


def manifest_keys() -> dict[str, set[str]]:
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    kinds = ('buildtool_depend', 'depend', 'exec_depend', 'test_depend')
    return {kind: {element.text.strip() for element in root.iter(kind)} for kind in kinds}


def requirements() -> tuple[dict[str, set[str]], set[str]]:
    """Map requirement -> rosdep keys it stands for; the keys said to be off the index."""
    stands_for: dict[str, set[str]] = {}
    off_index: set[str] = set()
    text = (ROOT / 'requirements.txt').read_text()
    for line in text.splitlines():
        requirement, _, comment = line.partition('#')
        if requirement.strip():
            match = re.match(r'\s*rosdep:\s*(.*)$', comment)
            assert match, f'requirements.txt: {line!r} names no rosdep key'
            keys = match.group(1).split('(')[0].split()
            name = re.split(r'[<>=!~ ]', requirement.strip())[0]
            stands_for[name] = set() if keys == ['-'] else set(keys)
    for found in re.findall(r'^# not on the package index: (.*)$', text, flags=re.M):
        off_index |= {key.strip() for key in found.split(',')}
    return stands_for, off_index


def test_every_key_of_package_xml_is_installed_without_ros_too():
    stands_for, off_index = requirements()
    covered = set().union(*stands_for.values())
    keys = set().union(*manifest_keys().values()) - {'ament_python'}
    missing = keys - covered - off_index
    assert not missing, f'package.xml keys with no requirements.txt line: {sorted(missing)}'


def test_every_requirement_stands_for_a_key_of_package_xml():
    stands_for, _ = requirements()
    keys = set().union(*manifest_keys().values())
    stale = {
        name: sorted(wanted - keys) for name, wanted in stands_for.items() if wanted - keys
    }
    assert not stale, f'requirements.txt names keys package.xml does not have: {stale}'


def test_every_key_resolves_for_jazzy_on_noble():
    unknown = set().union(*manifest_keys().values()) - set(ROSDEP_NOBLE) - ROS_PACKAGES
    assert not unknown, f'keys nobody checked against rosdistro: {sorted(unknown)}'


def test_rosdep_yaml_defines_the_keys_rosdistro_lacks_as_the_index_names_them():
    rules = yaml.safe_load((ROOT / 'rosdep.yaml').read_text())
    assert set(rules) == ROSDEP_OURS
    assert ROSDEP_OURS <= set().union(*manifest_keys().values())
    stands_for, _ = requirements()
    for key, rule in rules.items():
        (name,) = [name for name, keys in stands_for.items() if key in keys]
        # debian and ubuntu, the platforms the robot's PC runs, each through pip.
        assert {os: rule[os]['pip']['packages'] for os in rule} == {
            'debian': [name],
            'ubuntu': [name],
        }
        assert ROSDEP_NOBLE[key] == f'pip {name}'


def test_the_readme_lists_rosdep_yaml_as_a_rosdep_source_before_rosdep_install():
    readme = (ROOT / 'README.md').read_text()
    source = readme.index('azimut_force_guide/rosdep.yaml" ')
    assert '/etc/ros/rosdep/sources.list.d/' in readme[source:source + 200]
    assert source < readme.index('rosdep install --from-paths')


def test_the_launch_file_and_the_lifecycle_node_have_their_dependencies():
    exec_depends = manifest_keys()['exec_depend']
    assert {'launch_ros', 'lifecycle_msgs'} <= exec_depends


def test_versions_license_and_url_agree():
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    setup = (ROOT / 'setup.py').read_text()
    assert f"version='{root.findtext('version')}'" in setup
    assert f"license='{root.findtext('license')}'" in setup
    assert root.findtext('license') == 'Apache-2.0'
    assert 'Apache License' in (ROOT / 'LICENSE').read_text()[:200]
    urls = [element.text for element in root.iter('url')]
    assert urls and all(u.startswith('https://') and 'example' not in u for u in urls)
