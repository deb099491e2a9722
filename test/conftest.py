"""Test set-up shared by every test module.

DDS must stay on loopback (PLATFORM.md) and concurrent test runs on one machine must not
see each other's nodes, so this runs before any test module imports rclpy: it confines
discovery to localhost and picks a fresh ROS domain for this pytest run. Subprocesses
started by the tests inherit both.
"""

from __future__ import annotations

import os
import random

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 200))
