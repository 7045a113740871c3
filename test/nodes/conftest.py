"""One rclpy context per test module of the nodes."""

import pytest
import rclpy


@pytest.fixture(scope='module')
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()
