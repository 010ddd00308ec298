"""README's metric list is the metric registry's, word for word."""

import re
from pathlib import Path

from runner.analysis.registry import markdown_list

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCK = re.compile(r"^( *)<!-- metrics:[^\n]*-->\n(.*?)^ *<!-- /metrics -->$", re.MULTILINE | re.DOTALL)


def test_readme_metric_list_is_the_registry():
    found = BLOCK.findall(README.read_text(encoding="utf-8"))
    assert len(found) == 1, "README needs one <!-- metrics: ... --> ... <!-- /metrics --> block"
    indent, block = found[0]
    expected = "".join(f"{indent}{line}\n" for line in markdown_list().splitlines())
    assert block == expected, "README differs from the registry (CONTRIBUTING.md: regenerate the list)"


def test_readme_names_only_paths_that_exist():
    named = set(re.findall(r"(?<![\w/.-])runner/[\w./]*\w/?", README.read_text(encoding="utf-8")))
    assert named, "the pattern found no runner/ path in README"
    missing = sorted(p for p in named if not (README.parent / p).exists())
    assert missing == [], f"README names files that moved or went: {missing}"
