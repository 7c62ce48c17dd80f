"""Symbolic code never imports the physics world: a fresh interpreter that imports every module of
the symbolic layers (catalogue, scene, generator, relations, DAG, grouping, policy, task plan) holds
no simulator, robot, scenes, motion, skills or execution module afterwards."""

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SYMBOLIC_PACKAGES = ("tamp.relations", "tamp.grouping", "tamp.policy")
SYMBOLIC_MODULES = ("tamp.catalogue", "tamp.scene", "tamp.generator", "tamp.dag", "tamp.time_model", "tamp.task_plan")
FORBIDDEN = ("pybullet", "pybullet_data", "ompl", "scenes", "robots", "tamp.motion", "tamp.skills",
             "tamp.execution", "tamp.grasps")

# Imports each module in turn and names, for each forbidden module that appears, the import that
# brought it in. Prints one JSON object: {"<forbidden module>": "<symbolic module>", ...}.
PROBE = """
import importlib, json, pkgutil, sys
packages, modules, forbidden = json.loads(sys.argv[1])
names = list(modules)
for pkg in packages:
    names.append(pkg)
    names += [m.name for m in pkgutil.walk_packages(importlib.import_module(pkg).__path__, pkg + ".")]
def bad():
    return {m for m in sys.modules if any(m == f or m.startswith(f + ".") for f in forbidden)}
found = {}
for name in names:
    before = bad()
    importlib.import_module(name)
    for m in sorted(bad() - before):
        found[m] = name
print(json.dumps(found))
"""


def _forbidden_imports(packages, modules, forbidden=FORBIDDEN) -> dict[str, str]:
    args = json.dumps([list(packages), list(modules), list(forbidden)])
    out = subprocess.run([sys.executable, "-c", PROBE, args], cwd=ROOT, capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_symbolic_layers_import_no_physics_world():
    found = _forbidden_imports(SYMBOLIC_PACKAGES, SYMBOLIC_MODULES)
    assert found == {}, "symbolic modules import the physics world: " + ", ".join(
        f"{mod} (via {via})" for mod, via in sorted(found.items()))


def test_robot_limits_and_kinematics_import_no_simulator():
    """The one limits type and loader (robots/limits.py, robots/config.py) sit below the motion layer."""
    found = _forbidden_imports((), ("robots.limits", "robots.config", "robots.kinematics"),
                               ("pybullet", "ompl", "scenes", "tamp.motion", "tamp.skills", "tamp.execution"))
    assert found == {}, found


@pytest.mark.parametrize("module", ["scenes.world", "tamp.execution.hand_reach"])
def test_the_probe_sees_a_world_import(module):
    found = _forbidden_imports((), (module,))
    assert found.get("pybullet") == module


def _imported_names(path: Path) -> set[str]:
    """Every module an ``import`` statement in ``path`` names, top level or inside a function."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def _static_violations(files, forbidden) -> list[str]:
    return sorted(f"{f.relative_to(ROOT)}: {name}" for f in files for name in _imported_names(f)
                  if any(name == b or name.startswith(b + ".") for b in forbidden))


def test_no_deferred_import_reaches_the_physics_world_either():
    """Imports inside functions escape the fresh-interpreter probe; read them from the source."""
    files = [p for pkg in SYMBOLIC_PACKAGES for p in (ROOT / pkg.replace(".", "/")).rglob("*.py")]
    files += [ROOT / (m.replace(".", "/") + ".py") for m in SYMBOLIC_MODULES]
    assert _static_violations(files, FORBIDDEN) == []


def test_the_motion_layer_imports_nothing_above_it():
    """tamp/motion plans and times; the skills, the executor and the benchmarks build on it."""
    files = sorted((ROOT / "tamp" / "motion").rglob("*.py"))
    above = ("tamp.skills", "tamp.execution", "tamp.bench", "tamp.bench_motion", "tamp.commands", "tamp.cli")
    assert _static_violations(files, above) == []
