"""Every module of the package imports: a name removed in one module and still imported by
another (as `data frames --embedded` once was) fails here, not in a user's hands."""

import importlib
import os
import pkgutil

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

PACKAGES = ("asktoact", "asktoact.grounding", "asktoact.policy", "asktoact.sim")


def _modules() -> list[str]:
    names = []
    for pkg in PACKAGES:
        path = importlib.import_module(pkg).__path__
        names += [m.name for m in pkgutil.walk_packages(path, pkg + ".")]
    return sorted(set(names))


def test_there_are_modules_to_import():
    assert len(_modules()) > 100


@pytest.mark.parametrize("name", _modules())
def test_module_imports(name):
    importlib.import_module(name)
