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
"""What the benchmarks share: the robot's traffic at a rate, and the code a result measured."""

import dataclasses
import subprocess

from azimut_force_guide.bridge.faults import WheelSpeedCheck
from azimut_force_guide.core.geometry import WheelEncoders
from azimut_force_guide.guide.plausibility import PlausibilityLimits, SensorPlausibility
from azimut_force_guide.protocol import AzimutCodec
from azimut_force_guide.protocol.assembly import WheelSet
from azimut_force_guide.protocol.messages import HandleWrench, RobotStatus, SteerState, WheelState
from bench import common
import pytest

CODEC = AzimutCodec()


def decoded(samples):
    return [[CODEC.decode(frame_id, bytes(data)) for frame_id, data in s] for s in samples]


def test_the_trial_at_its_own_rate_is_its_frames():
    assert common.sample_frames() == common.trial_frames()
    assert common.sample_frames(common.TRIAL_RATE_HZ) == common.trial_frames()


@pytest.mark.parametrize('rate_hz', [500.0, 1000.0])
def test_the_trial_at_a_higher_rate_is_a_plausible_robot_whose_counters_cycle(rate_hz):
    samples = decoded(common.sample_frames(rate_hz))
    assert len(samples) == round(common.CYCLE_SAMPLES * rate_hz / common.TRIAL_RATE_HZ)
    assert len(samples) % 256 == 0
    # Twice round the cycle: its wrap is a sample like any other.
    check = SensorPlausibility(dataclasses.replace(PlausibilityLimits(), rate_hz=rate_hz))
    for n in range(2 * len(samples)):
        records = samples[n % len(samples)]
        steer = [r for r in records if isinstance(r, SteerState)]
        assert [r.wheel for r in steer] == [0, 1, 2, 3]
        assert {r.counter for r in records if not isinstance(r, RobotStatus)} == {n % 256}
        problem = check.check([r.torque_nm for r in steer], [r.steer_angle_rad for r in steer])
        assert problem == '', f'sample {n}: {problem}'
    statuses = [n for n, records in enumerate(samples) if isinstance(records[-1], RobotStatus)]
    assert statuses == list(range(0, len(samples), round(rate_hz / common.STATUS_RATE_HZ)))


def test_played_at_1_khz_as_recorded_the_trial_is_a_robot_ten_times_too_fast():
    # Why sample_frames resamples: the guide would fault, and a faulted guide is not measured.
    check = SensorPlausibility(dataclasses.replace(PlausibilityLimits(), rate_hz=1000.0))
    problems = []
    for records in decoded(common.trial_frames()):
        steer = [r for r in records if isinstance(r, SteerState)]
        problems.append(
            check.check([r.torque_nm for r in steer], [r.steer_angle_rad for r in steer])
        )
    assert any('steer angle jumped' in p for p in problems)


def test_a_resampled_sample_lies_between_the_trial_samples_on_either_side():
    trial = decoded(common.trial_frames())
    twice = decoded(common.sample_frames(2 * common.TRIAL_RATE_HZ))
    for n in (1, 301, 777):
        before, after, middle = trial[n // 2], trial[n // 2 + 1], twice[n]
        for a, b, m in zip(before[:9], after[:9], middle[:9], strict=True):
            assert type(m) is type(a)
            for field in dataclasses.fields(m):
                value = getattr(m, field.name)
                if isinstance(value, float):
                    half = (getattr(a, field.name) + getattr(b, field.name)) / 2
                    assert value == pytest.approx(half, abs=0.002), field.name
        wrench = next(r for r in middle if isinstance(r, HandleWrench))
        assert wrench.counter == n % 256


def test_a_cycle_is_whole_counter_periods_on_the_trial_motions_time():
    # At the trial's rate, one lap of its 768 samples, as recorded.
    assert common.cycle_length(768, 100.0) == (768, 1)
    # 43.3 Hz: one lap would be 256 samples for 332.8, the motion 1.3 times too fast; the
    # fewest laps on time within 2 % are 7: 2329.6 samples' worth in 2304.
    rate_hz = 390.0 / 9.0
    count, laps = common.cycle_length(768, rate_hz)
    assert (count, laps) == (2304, 7)
    assert abs(count / (laps * 768 * rate_hz / 100.0) - 1.0) <= 0.02
    samples = common.sample_frames(rate_hz)
    assert len(samples) == count


def test_a_rate_too_low_for_a_cycle_on_time_is_refused():
    with pytest.raises(ValueError, match='too low'):
        common.cycle_length(768, 0.001)


def test_a_rate_that_is_not_positive_is_refused():
    with pytest.raises(ValueError, match='positive'):
        common.resampled(common.trial_frames(), 0.0)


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


def _speed_check_reasons(played, rate_hz):
    """Run the bridge's wheel-speed check (defaults) over played samples; give its reasons."""
    encoders = WheelEncoders()
    # Any gap of up to 10 periods judged (the bridge judges up to 6 at 100 Hz).
    check = WheelSpeedCheck(
        rate_hz, encoders.wheel_radius_m, encoders.encoder_counts_per_rev, 0.05, 10, 10
    )
    reasons = set()
    for k, frames in enumerate(played):
        wheels = tuple(
            r for r in (CODEC.decode(m.arbitration_id, m.data) for m in frames)
            if isinstance(r, WheelState)
        )
        check.on_wheels(WheelSet(wheels[0].counter, wheels, k / rate_hz))  # played on time
        reasons.add(check.reason)
    return reasons - {''}


@pytest.mark.parametrize('rate_hz', [common.TRIAL_RATE_HZ, 500.0])
def test_played_lap_after_lap_the_wheels_roll_on_as_their_speeds_say(rate_hz):
    cycle = common.sample_frames(rate_hz)
    played = common.looped_messages(cycle, rate_hz, 2 * len(cycle) + 20)
    assert len(played) == 3 * len(cycle)  # three laps prepared, each its own encoders
    assert _speed_check_reasons(played, rate_hz) == set()
    # Cycled as recorded, the encoders jump back at the lap: a robot that teleports.
    as_recorded = [common.messages(s) for s in cycle] * 2
    reasons = _speed_check_reasons(as_recorded, rate_hz)
    assert reasons
    assert all('wheel speed disagrees with the encoder on wheel 0' in r for r in reasons)


def test_streamed_laps_are_the_prepared_laps_one_lap_held_at_a_time():
    cycle = common.sample_frames()
    prepared = common.looped_messages(cycle, common.TRIAL_RATE_HZ, 3 * len(cycle))
    streamed = common.StreamedLaps(cycle, common.TRIAL_RATE_HZ, laps=3)
    assert len(streamed) == len(prepared)

    def frames(sample):
        return [(m.arbitration_id, bytes(m.data)) for m in sample]

    for n in (0, len(cycle) - 1, len(cycle), 2 * len(cycle) + 5):
        assert frames(streamed[n]) == frames(prepared[n])
        assert streamed._current[0] == n // len(cycle)  # only that lap made
