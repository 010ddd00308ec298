"""Shared helpers: writing small scenario files into a temporary folder."""

from pathlib import Path

import pytest


@pytest.fixture
def write_yaml(tmp_path):
    """write_yaml(text, name="s.yaml") -> Path of a scenario file in tmp_path."""

    def write(text: str, name: str = "s.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text.lstrip("\n"), encoding="utf-8")
        return path

    return write
