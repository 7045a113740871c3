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
"""A benchmark result names the code it measured, uncommitted changes included."""

import subprocess

from bench import common


def git(repo, *args):
    return subprocess.run(['git', *args], cwd=repo, check=True, capture_output=True, text=True)


def test_a_dirty_tree_is_recorded_with_the_hash_of_its_changes(tmp_path, monkeypatch):
    git(tmp_path, 'init', '-q')
    (tmp_path / 'code.py').write_text('x = 1\n')
    git(tmp_path, 'add', '.')
    git(tmp_path, '-c', 'user.name=t', '-c', 'user.email=t@t', 'commit', '-qm', 'one')
    monkeypatch.setattr(common, 'ROOT', tmp_path)
    clean = common.source_state()
    assert clean['commit'] == git(tmp_path, 'rev-parse', 'HEAD').stdout.strip()
    assert (clean['dirty'], clean['diff_sha256']) == (False, '')
    (tmp_path / 'code.py').write_text('x = 2\n')
    dirty = common.source_state()
    assert dirty['commit'] == clean['commit'] and dirty['dirty']
    assert len(dirty['diff_sha256']) == 64
    (tmp_path / 'code.py').write_text('x = 3\n')
    assert common.source_state()['diff_sha256'] != dirty['diff_sha256']
    # The results themselves are not the code: writing them does not make the tree dirty.
    (tmp_path / 'code.py').write_text('x = 1\n')
    (tmp_path / 'bench' / 'results').mkdir(parents=True)
    (tmp_path / 'bench' / 'results' / 'x.json').write_text('{}\n')
    git(tmp_path, 'add', '.')
    assert not common.source_state()['dirty']
