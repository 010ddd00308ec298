"""Packaging: one version, `python -m runner`, the typed marker, and CI's pins covering every dependency."""

import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest

import runner

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def pyproject() -> dict:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def _name(requirement: str) -> str:
    """The normalised project name of a requirement such as `PyYAML>=6.0` (PEP 503)."""
    return re.sub(r"[-_.]+", "-", re.match(r"[A-Za-z0-9][A-Za-z0-9._-]*", requirement).group()).lower()


def test_installed_version_is_the_package_version():
    assert importlib.metadata.version("diffdrive-runner") == runner.__version__


def test_python_dash_m_runner_is_the_command():
    done = subprocess.run(
        [sys.executable, "-m", "runner", "--help"], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: runner ")
    assert importlib.metadata.entry_points(group="console_scripts", name="runner")


def test_package_ships_its_typed_marker_and_robot(pyproject):
    shipped = pyproject["tool"]["setuptools"]["package-data"]["runner"]
    for name in ("py.typed", "urdf/diffbot.urdf"):
        assert any(Path(name).match(pattern) for pattern in shipped), name
        assert (ROOT / "runner" / name).is_file(), name


def test_constraints_pin_every_dependency(pyproject):
    pins = {}
    for line in (ROOT / "constraints.txt").read_text(encoding="utf-8").splitlines():
        if line and not line.startswith("#"):
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not an exact pin"
            pins[_name(name)] = version
    project = pyproject["project"]
    wanted = project["dependencies"] + [
        r for extra in project["optional-dependencies"].values() for r in extra
    ]
    assert sorted(_name(r) for r in wanted if _name(r) not in pins) == []
    for requirement in wanted:  # a tool pinned in pyproject (ruff==X) is pinned to the same version
        if "==" in requirement:
            assert pins[_name(requirement)] == requirement.split("==")[1], requirement
