"""The simulated robot on a python-can bus: the same tests on the virtual bus and on vcan0."""

import can
import numpy as np
import pytest

from azimut_force_guide.protocol import AzimutCodec, IcrCommand, RobotStatus, SteerState
from azimut_force_guide.resources import config_file
from azimut_force_guide.sim.trial import SimulatedRobot
from azimut_force_guide.sim.user import load_course
from azimut_force_guide.sim_bus import BusSimulator
from test.can_tiers import TIERS, TIME_SCALE, Monitor, make_tier, wait_for

CODEC = AzimutCodec()
# In slow motion the robot samples at 100 Hz / TIME_SCALE: simulated time runs at the wall
# clock's pace with fewer samples, so 100 samples take TIME_SCALE simulated seconds.
RATE_HZ = 100.0 / TIME_SCALE


@pytest.fixture(params=TIERS)
def tier(request):
    return make_tier(request.param)


def robot(**kwargs) -> SimulatedRobot:
    course = load_course(config_file('courses/straight_4m.yaml'))
    return SimulatedRobot(CODEC, course, rate_hz=RATE_HZ, watchdog_s=0.1 * TIME_SCALE, **kwargs)


def test_frames_of_every_sample_go_out_at_the_robot_rate(tier):
    monitor = Monitor(tier.bus())
    monitor.start()
    truths = []
    simulator = BusSimulator(tier.bus(), robot(), truths.append, max_time_s=TIME_SCALE)
    try:
        simulator.start()
        assert wait_for(simulator.finished.is_set, 10.0)
        assert wait_for(lambda: len(monitor.frames) >= 100 * 9, 2.0), len(monitor.frames)
    finally:
        simulator.stop()
        monitor.stop()
        monitor._bus.shutdown()
    assert not simulator.error
    assert simulator.reason == f'time limit {TIME_SCALE:g} s'
    assert simulator.samples_sent == 100 == len(truths)
    records = [CODEC.decode(m.arbitration_id, m.data) for m in monitor.frames]
    steer = [r for r in records if isinstance(r, SteerState)]
    assert len(steer) == 400 and {r.wheel for r in steer} == {0, 1, 2, 3}
    # Counters run 0..99, four STEER_STATE frames each, in order.
    assert [r.counter for r in steer[::4]] == list(range(100))
    assert sum(isinstance(r, RobotStatus) for r in records) == 10
    # 100 samples in about 1 s of wall time (scaled): the simulator keeps the robot's clock,
    # never faster. Slower only where it cannot keep up (the emulated guest runs the 1 kHz
    # physics at about half real time), and then it counts the overruns.
    span_s = monitor.frames[-1].timestamp - monitor.frames[0].timestamp
    assert span_s > 0.9 * TIME_SCALE
    if simulator.overruns == 0:
        assert span_s < 1.5 * TIME_SCALE
    else:
        assert span_s > 1.0 * TIME_SCALE
    assert truths[-1].sim_time_s == pytest.approx(TIME_SCALE)


def test_commands_from_the_bus_drive_the_firmware(tier):
    commander = tier.bus()
    simulated = robot()
    simulator = BusSimulator(tier.bus(), simulated, max_time_s=3.0 * TIME_SCALE)
    try:
        simulator.start()
        # Arm (enable = 0), then straight ahead: X = 1, negative velocity ratio (spec).
        for enable, ratio in [(False, 0.0)] * 5 + [(True, -0.4)] * 150:
            frame_id, data = CODEC.encode(IcrCommand(1.0, 0.0, ratio, 1, enable, 0))
            commander.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
            if simulator.finished.wait(0.01 * TIME_SCALE):
                break
        assert wait_for(lambda: simulated.firmware.commands_received >= 100, 5.0)
    finally:
        simulator.stop()
        commander.shutdown()
    assert simulated.firmware.last_command.velocity_ratio == pytest.approx(-0.4, abs=1e-3)
    # The wheels were driven forward (ratio -0.4 of 0.5 m/s).
    assert np.all(simulated.physics.speed_target == pytest.approx(0.2, abs=0.01))


class _DeadBus(can.BusABC):
    """Every send fails as if the interface vanished."""

    def __init__(self):
        super().__init__(channel='dead')
        self.shut = False

    def _recv_internal(self, timeout):
        return None, False

    def send(self, msg, timeout=None):
        raise can.CanOperationError('No such device', error_code=19)

    def shutdown(self):
        self.shut = True
        super().shutdown()


def test_a_bus_that_cannot_send_ends_the_run_with_the_reason():
    bus = _DeadBus()
    simulator = BusSimulator(bus, robot(), max_time_s=60.0)
    simulator.start()
    assert simulator.finished.wait(10.0 * TIME_SCALE)
    assert 'simulator cannot send' in simulator.error and 'No such device' in simulator.error
    assert simulator.reason == simulator.error
    assert bus.shut  # the bus is released


def test_error_and_extended_frames_do_not_reach_the_firmware():
    bus = can.Bus(interface='virtual', channel='azimut-sim-odd', receive_own_messages=False)
    sender = can.Bus(interface='virtual', channel='azimut-sim-odd')
    simulated = robot()
    simulator = BusSimulator(bus, simulated, max_time_s=0.5)
    try:
        frame_id, data = CODEC.encode(IcrCommand(1.0, 0.0, 0.0, 1, False, 0))
        sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=True))
        sender.send(can.Message(is_error_frame=True, arbitration_id=0x4, data=bytes(8)))
        sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        simulator.start()
        assert simulator.finished.wait(10.0)
    finally:
        simulator.stop()
        sender.shutdown()
    assert simulator.frames_received == 1
    assert simulated.firmware.commands_received == 1
