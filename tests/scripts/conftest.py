"""The one loader of ``scripts/*.py`` for their tests (the scripts are not a package)."""

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def _load(name: str):
    """``scripts/<name>.py`` as a module, registered in ``sys.modules`` (dataclasses look their module up there)."""
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    sys.modules.setdefault(name, importlib.util.module_from_spec(spec))
    spec.loader.exec_module(sys.modules[name])
    return sys.modules[name]


@pytest.fixture
def load_script():
    """``load_script(name)``: the module of ``scripts/<name>.py``."""
    return _load
