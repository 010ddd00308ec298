"""README's metric list is the metric registry's, word for word; the docs name no file that moved."""

import re
from pathlib import Path

import pytest

from runner.analysis.registry import markdown_list

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCK = re.compile(r"^( *)<!-- metrics:[^\n]*-->\n(.*?)^ *<!-- /metrics -->$", re.MULTILINE | re.DOTALL)


def test_readme_metric_list_is_the_registry():
    found = BLOCK.findall(README.read_text(encoding="utf-8"))
    assert len(found) == 1, "README needs one <!-- metrics: ... --> ... <!-- /metrics --> block"
    indent, block = found[0]
    expected = "".join(f"{indent}{line}\n" for line in markdown_list().splitlines())
    assert block == expected, "README differs from the registry (CONTRIBUTING.md: regenerate the list)"


@pytest.mark.parametrize("doc", ["README.md", "CONTRIBUTING.md"])
def test_docs_name_only_paths_that_exist(doc):
    named = set(re.findall(r"(?<![\w/.-])runner/[\w./]*\w/?", (ROOT / doc).read_text(encoding="utf-8")))
    assert named, f"the pattern found no runner/ path in {doc}"
    missing = sorted(p for p in named if not (ROOT / p).exists())
    assert missing == [], f"{doc} names files that moved or went: {missing}"
