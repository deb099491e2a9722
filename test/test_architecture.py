"""The layering of README's architecture picture, checked on the source: who may import whom.

Every import statement counts, also those inside functions and under ``TYPE_CHECKING``, because
each of them is a dependency a reader has to follow.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "dual_grasp"

# room -> the rooms it may import (besides itself and the top-level helpers errors/resources)
ALLOWED = {
    "model": set(),
    "planning": {"model"},
    "control": {"model"},
    "sim": {"model"},
    "recording": set(),
    "analysis": {"model", "recording"},
    "nodes": {"model", "planning", "control", "sim", "recording", "analysis"},
    "app": {"model", "planning", "control", "sim", "recording", "analysis", "nodes"},
}
TOP_LEVEL = {"dual_grasp.errors", "dual_grasp.resources", "dual_grasp.topics", "dual_grasp"}
PURE = ("model", "planning", "control", "sim", "recording", "analysis")  # no ROS in these


def _module_name(f: Path) -> str:
    parts = f.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(f: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


MODULES = {_module_name(f): f for f in ROOT.rglob("*.py")}
GRAPH = {m: {d for d in _imports(f) if d in MODULES and d != m} for m, f in MODULES.items()}


def _room(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in ALLOWED else None


def test_no_import_cycle() -> None:
    state: dict[str, int] = {}  # 1 = on the stack, 2 = done

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for d in sorted(GRAPH[m]):
            if state.get(d) == 1:
                cycle = stack[stack.index(d):] + [d] if d in stack else [m, d]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if d not in state:
                visit(d, [*stack, d])
        state[m] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m, [m])


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _room(m)))
def test_layers_point_down(module: str) -> None:
    room = _room(module)
    for dep in GRAPH[module]:
        if dep in TOP_LEVEL:
            continue
        other = _room(dep)
        assert other == room or other in ALLOWED[room], f"{module} imports {dep}: {room}/ may not import {other}/"
    assert "dual_grasp.cli" not in GRAPH[module], f"{module} imports the CLI"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _room(m) in PURE))
def test_pure_layers_import_no_ros(module: str) -> None:
    ros = {i for i in _imports(MODULES[module]) if i.split(".")[0] in {"rclpy", "dual_grasp_msgs", "std_msgs",
                                                                         "geometry_msgs", "sensor_msgs", "std_srvs"}}
    assert not ros, f"{module} imports ROS: {sorted(ros)}"


@pytest.mark.parametrize("module", ["dual_grasp.nodes.admittance_node", "dual_grasp.nodes.fake_hardware_node"])
def test_robot_side_processes_do_not_load_the_solver(module: str) -> None:
    """The 500 Hz controller and the fake hardware import numpy, the model and their own layer: no CasADi."""
    code = (f"import sys, {module}; bad = sorted(m for m in sys.modules if m.split('.')[0] == 'casadi' "
            "or m.startswith('dual_grasp.planning') or m.startswith('dual_grasp.app')); print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_the_cycle_check_can_fail(tmp_path: Path) -> None:
    """The graph builder sees an import inside a function (what a cycle hides behind)."""
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from dual_grasp.cli import main\n", encoding="utf-8")
    assert "dual_grasp.cli" in _imports(f)
