"""Fuzz the front door: mutants of the shipped scenarios and random bytes.

Only ScenarioError may escape the loader, whatever a file holds; a mutant it accepts must simulate
0.5 s without any exception but the runner's own (a divergence guard ending the run is a result).
A seeded generator of our own (no Hypothesis: the cases are the same on every run, and the shrunk
example would be a YAML file anyway). The default run covers a few thousand files; `-m slow` many more.
"""

from __future__ import annotations

import copy
import math
import random
import shutil
import tempfile
import time
import warnings
from pathlib import Path

import pytest
import yaml

from runner.errors import RunnerError, ScenarioError
from runner.scenario.schema import load_scenarios

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"

#: Values a mutation may write anywhere: wrong types, non-finite, huge, tiny, empty, nested.
VALUES = [
    math.nan, math.inf, -math.inf, 0, -1, 1, 0.5, 1e-320, 1e308, 10**30, -(10**30), 1e9, 33,
    "5", "", "x" * 300, "nan", "0x20", True, False, None, [], {}, [1, 2], [1, 2, 3], [[0, 0], [1, 1]],
    {"a": 1}, {"type": "circle"}, {"center": [0, 0], "radius": 1e-6}, "/dev/zero", "/etc/shadow",
    "a\x00b", "../" * 300, "orange", "ramp", "ekf", "odometry",
]  # fmt: skip
#: Raw text a mutation may splice into a file.
SNIPPETS = [
    "\x00", "\x01", "\xff", "\ud7ff", "{", "[" * 600, "&a [*a]", "*nowhere", "!!python/object:os.system {}",
    "? {a: 1}\n: 2\n", "<<: *a\n", "\t", "duration: 1\nduration: 2\n", "extends: /etc/shadow\n",
    "extends: /dev/zero\n", "extends: 'a\x00.yaml'\n", "\n  - ", ": :", "!!set {a, b}",
]  # fmt: skip


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """A copy of the shipped scenarios (bases included) and their parsed data."""
    shm = Path("/dev/shm")
    root = (
        Path(tempfile.mkdtemp(dir=shm)) if shm.is_dir() else tmp_path_factory.mktemp("fuzz")
    )  # many small writes
    shutil.copytree(SCENARIOS, root / "scenarios")
    files = sorted((root / "scenarios").rglob("*.yaml"))
    yield root, [(f, yaml.safe_load(f.read_text())) for f in files]
    shutil.rmtree(root, ignore_errors=True)


def _paths(node, loc=()):
    yield loc
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        yield from _paths(value, loc + (key,))


def _mutate_data(rng: random.Random, data):
    data = copy.deepcopy(data)
    for _ in range(rng.randint(1, 3)):
        loc = rng.choice(list(_paths(data)))
        if not loc:
            continue
        parent = data
        for seg in loc[:-1]:
            parent = parent[seg]
        action = rng.random()
        if action < 0.7:
            parent[loc[-1]] = copy.deepcopy(rng.choice(VALUES))
        elif action < 0.85 and isinstance(parent, dict):
            del parent[loc[-1]]
        elif isinstance(parent, dict):
            parent[
                rng.choice(["limits", "extends", "robots", "matrix", "sensors", "zone", "x_" + str(loc[-1])])
            ] = copy.deepcopy(rng.choice(VALUES))
    return data


def _mutate_text(rng: random.Random, text: str) -> bytes:
    raw = text.encode("utf-8", "surrogatepass")
    action = rng.random()
    cut = rng.randint(0, len(raw))
    if action < 0.4:
        raw = raw[:cut] + rng.choice(SNIPPETS).encode("utf-8", "surrogatepass") + raw[cut:]
    elif action < 0.6:
        raw = raw[:cut]
    elif action < 0.8:
        raw = bytearray(raw)
        for _ in range(rng.randint(1, 5)):
            if raw:
                raw[rng.randrange(len(raw))] = rng.randrange(256)
        raw = bytes(raw)
    else:
        raw = bytes(rng.randrange(256) for _ in range(rng.randint(0, 400)))
    return raw


def _case(rng: random.Random, corpus, target: Path) -> Path:
    """Write one fuzz case next to the shipped files (so their `extends:` resolve) and return it."""
    original, data = rng.choice(corpus[1])
    target = original.parent / target.name
    if rng.random() < 0.6:
        try:
            target.write_text(yaml.safe_dump(_mutate_data(rng, data), allow_unicode=True), encoding="utf-8")
        except (yaml.YAMLError, UnicodeEncodeError):
            target.write_bytes(_mutate_text(rng, original.read_text()))
    else:
        target.write_bytes(_mutate_text(rng, original.read_text()))
    return target


def _fuzz(corpus, cases: int, runs: int, seed: int) -> dict:
    rng = random.Random(seed)
    counts = {"cases": 0, "accepted": 0, "refused": 0, "crashes": 0, "runs": 0, "run_failures": 0}
    accepted = []
    for i in range(cases):
        path = _case(rng, corpus, Path(f"zz_fuzz_{i % 7}.yaml"))
        counts["cases"] += 1
        try:
            load_scenarios(path)
        except ScenarioError as exc:
            assert exc.problems and all(isinstance(p, str) and "\n" not in p for p in exc.problems)
            counts["refused"] += 1
            continue
        except Exception as exc:  # noqa: BLE001 - this is what the fuzz looks for
            counts["crashes"] += 1
            raise AssertionError(f"{type(exc).__name__} from {path.read_bytes()[:2000]!r}") from exc
        counts["accepted"] += 1
        if len(accepted) < runs:
            accepted.append(path.read_bytes())
    for raw in accepted:
        counts["runs"] += 1
        counts["run_failures"] += _run_briefly(corpus, raw)
    return counts


def _run_briefly(corpus, raw: bytes) -> int:
    """Simulate an accepted mutant for 0.5 s; 1 if it ended with the runner's own error, else 0."""
    from runner.sim import engine

    path = corpus[0] / "scenarios" / "zz_run.yaml"
    path.write_bytes(raw)
    try:
        scenarios = load_scenarios(path, ["duration=0.5", "seeds=1"])
    except ScenarioError:
        return 0  # 0.5 s is shorter than its control period
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # a NaN cast to counts is garbage, not a run
            engine.run(scenarios[0])
    except RunnerError:
        return 1
    except Exception as exc:  # noqa: BLE001 - this is what the fuzz looks for
        raise AssertionError(f"{type(exc).__name__}: {exc} from {raw[:2000]!r}") from exc
    return 0


def test_only_scenario_errors_escape_and_accepted_mutants_run(corpus):
    start = time.perf_counter()
    counts = _fuzz(corpus, cases=3000, runs=5, seed=11)
    print(f"fuzz: {counts} in {time.perf_counter() - start:.1f} s")
    assert counts["crashes"] == 0
    assert counts["accepted"] > 50 and counts["refused"] > 1000  # the mutations reach both sides


@pytest.mark.slow
def test_fuzz_many_more(corpus):
    counts = _fuzz(corpus, cases=20_000, runs=100, seed=12)
    print(f"fuzz: {counts}")
    assert counts["crashes"] == 0
