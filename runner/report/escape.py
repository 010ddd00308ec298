"""Making any text safe inside a report: XML 1.0, Markdown table cells, strict JSON."""

from __future__ import annotations

import html
import math
import re

#: Characters XML 1.0 does not allow, even escaped.
_NOT_XML = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def xml_text(text: str) -> str:
    """`text` with the characters XML cannot hold written as `\\xNN` (ElementTree escapes the rest)."""
    return _NOT_XML.sub(lambda m: f"\\x{ord(m.group()):02x}", text)


def markdown_cell(text: str) -> str:
    """`text` as one Markdown table cell or list item: HTML escaped, pipes escaped, newlines as <br>."""
    text = html.escape(xml_text(str(text)), quote=False).replace("|", "\\|")
    return re.sub(r"\r\n|\r|\n", "<br>", text)


def finite_json(value, where: str = "", notes: list[str] | None = None):
    """A copy of `value` with non-finite floats as None; each replacement noted in `notes`."""
    if isinstance(value, float) and not math.isfinite(value):
        if notes is not None:
            notes.append(f"{where or '(top)'} was {value!r}, written as null")
        return None
    if isinstance(value, dict):
        return {k: finite_json(v, f"{where}.{k}" if where else str(k), notes) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v, f"{where}[{i}]", notes) for i, v in enumerate(value)]
    return value
