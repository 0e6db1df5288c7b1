"""ROS test helpers: a ROS domain of this test run's own, and loopback-only discovery."""

from __future__ import annotations

import os

import pytest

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
