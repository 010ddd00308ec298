"""Files that ship inside the package."""

from pathlib import Path

BUNDLED_URDF = Path(__file__).resolve().parent / "urdf" / "diffbot.urdf"
