"""The pure parts load lazily: importing them, `runner --help` and `runner lint` pull in no simulator,
renderer, plotting or filtering library (they cost seconds at start-up); lint loads PyBullet alone,
to stand each robot on the ground (runner.sim.rest: 0.5 s for the whole of scenarios/)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("pybullet", "cv2", "matplotlib", "filterpy", "scipy", "ray")

# Run in order in one fresh interpreter; after each step, the heavy modules loaded so far. Steps are
# cumulative, so the first step that shows a module is the one that loaded it.
STEPS = {
    "import runner": "import runner",
    "runner.load_scenario": "runner.load_scenario",
    "import runner.core.control": "import runner.core.control",
    "import runner.scenario.load": "import runner.scenario.load",
    "import runner.cli": "import runner.cli",
    "runner --help": "runner.cli.main(['--help'])",
    "runner lint scenarios/": "assert runner.cli.main(['lint', 'scenarios/']) == 0",
    # The control: the probe does see a heavy module when one is loaded.
    "import runner.render.overlay": "import runner.render.overlay",
}

PROBE = """
import contextlib, io, json, sys
heavy, steps, seen = {heavy!r}, {steps!r}, {{}}
for name, code in steps.items():
    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
        exec(code)
    seen[name] = sorted(h for h in heavy if h in sys.modules)
print(json.dumps(seen))
"""


@pytest.fixture(scope="module")
def loaded() -> dict[str, list[str]]:
    probe = PROBE.format(heavy=HEAVY, steps=STEPS)
    done = subprocess.run(
        [sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


#: What a step may load: lint stands the robots in PyBullet, without its renderer or anything else.
ALLOWED = {"runner lint scenarios/": ["pybullet"]}


@pytest.mark.parametrize("step", [s for s in STEPS if s != "import runner.render.overlay"])
def test_step_loads_no_heavy_library(loaded, step):
    assert loaded[step] == ALLOWED.get(step, [])


def test_the_probe_sees_a_heavy_library(loaded):
    assert "cv2" in loaded["import runner.render.overlay"]
