"""The shared node runner keeps DDS discovery on this machine unless the user chose otherwise."""

from __future__ import annotations

import os
import subprocess
import sys

SCRIPT = """
import os
from dual_grasp.errors import ConfigError
from dual_grasp.nodes._runner import run_node

def factory():
    print("range=" + os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "<unset>"), flush=True)
    raise ConfigError("probe", "stop here")

raise SystemExit(run_node(factory, ["probe"]))
"""


def _run(env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=60)


def test_nodes_default_to_localhost_discovery():
    env = {k: v for k, v in os.environ.items() if k != "ROS_AUTOMATIC_DISCOVERY_RANGE"}
    out = _run(env)
    assert out.returncode == 2, out.stderr
    assert "range=LOCALHOST" in out.stdout


def test_a_user_choice_is_kept():
    # OFF (no discovery at all) rather than SUBNET: this machine must send nothing off loopback.
    out = _run({**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"})
    assert out.returncode == 2, out.stderr
    assert "range=OFF" in out.stdout
