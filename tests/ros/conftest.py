"""ROS test helpers: a ROS domain of this test run's own, and loopback-only discovery."""

from __future__ import annotations

import os

import pytest
import rclpy

from uav_coop_ros.domains import claim_domain

_DOMAIN, _LOCK = claim_domain()
os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


@pytest.fixture
def domain():
    """A fresh domain for one test (released afterwards)."""
    d, fh = claim_domain()
    yield d
    fh.close()


@pytest.fixture(scope="module")
def fuzz_context():
    """One private rclpy context for a module's fuzzed nodes (built once: the fuzzers send
    thousands of messages into the same nodes)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)
