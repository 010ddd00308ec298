"""A corpus of invalid scenario files (tests/invalid/*.yaml) and the exact lines each must produce."""

from pathlib import Path

import pytest

from runner.errors import ScenarioError
from runner.scenario.schema import load_scenarios

CORPUS = Path(__file__).resolve().parent / "invalid"


@pytest.mark.parametrize("path", sorted(CORPUS.glob("*.yaml")), ids=lambda p: p.stem)
def test_exact_messages(path):
    expected = [f"{CORPUS}/{line}" for line in path.with_suffix(".expected").read_text().splitlines()]
    with pytest.raises(ScenarioError) as info:
        load_scenarios(path)
    assert info.value.problems == expected
