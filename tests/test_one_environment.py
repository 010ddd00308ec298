"""README's test command runs what CI runs: the same extras installed, and a test skipped for want of an
optional extra says so, by name, in pytest's summary."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: An editable install of the project with extras: `-e '.[dev,ray,docs]'`.
EDITABLE = re.compile(r"""pip install [^\n]*-e '\.\[([a-z,]+)\]'""")


def extras(text: str) -> set[str]:
    found = EDITABLE.findall(text)
    assert len(found) == 1, found  # one install of the project
    return set(found[0].split(","))


def test_readme_installs_the_extras_ci_installs():
    readme = (ROOT / "README.md").read_text(encoding="utf-8").split("\n## ")[0]  # the top: install, test
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert extras(readme) == extras(ci)
    assert "python -m pytest" in readme


def test_pytest_reports_why_it_skipped():
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    reports = [o for o in pyproject["tool"]["pytest"]["ini_options"]["addopts"].split() if o.startswith("-r")]
    assert reports and "s" in reports[0] and {"f", "E"} <= set(reports[0])  # skips, failures, errors


def test_without_ray_the_ray_module_runs_what_needs_none_and_names_what_it_skipped():
    """The Ray module in a process where `import ray` fails: its Ray-free tests pass, the rest are
    skipped, each with the module's name and the reason in the summary."""
    hide_ray = "import sys, pytest; sys.modules['ray'] = None; sys.exit(pytest.main(sys.argv[1:]))"
    done = subprocess.run(
        [sys.executable, "-c", hide_ray, "tests/test_ray_backend.py", "-q", "-p", "no:cacheprovider"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    passed, skipped = map(int, re.search(r"(\d+) passed, (\d+) skipped", done.stdout).groups())
    assert passed >= 2 and skipped >= 1, done.stdout
    reasons = [line for line in done.stdout.splitlines() if line.startswith("SKIPPED")]
    assert sum(int(re.match(r"SKIPPED \[(\d+)\]", line)[1]) for line in reasons) == skipped, done.stdout
    assert all("tests/test_ray_backend.py:" in line and "Ray is not installed" in line for line in reasons)
