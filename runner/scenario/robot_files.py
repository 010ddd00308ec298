"""The files a robot description is made of, as ROS packages ship them: xacro expanded, package:// and
file:// names resolved, every asset kept inside its package's folder or the scenario's tree.

No ROS is needed: `xacro` (PyPI) expands the file, and `package://NAME/...` is looked up, in order, in
the scenario's `packages:` map, in ROS_PACKAGE_PATH, and in the nearest folder above the URDF whose
package.xml names NAME. Errors are ValueErrors with one line that quotes nothing of the file's content
(but xacro's own message, which names the macro or property at fault).
"""

from __future__ import annotations

import contextlib
import os
import re
import threading
import xml.etree.ElementTree as ET
from pathlib import Path

from runner.errors import ScenarioError
from runner.scenario.yamlsource import path_problem, read_capped

_DECLARES_XACRO = re.compile(r"<robot\b[^>]*\bxmlns:xacro\s*=", re.DOTALL)
_PACKAGE_XML_BYTES = 1 << 20


def regular_file_problem(path: Path) -> str | None:
    """path_problem, and a device is no file either: a mesh or an included file is read whole."""
    problem = path_problem(path)
    if problem is None and not path.is_file():
        return "is not a file"
    return problem


def read_text(path: Path, max_bytes: int, what: str) -> str:
    """`path`'s text through read_capped (regular files only, at most max_bytes), or a ValueError."""
    try:
        return read_capped(path, max_bytes, what)
    except ScenarioError as exc:
        raise ValueError(exc.problems[0].split(": ", 1)[-1]) from None


def is_xacro(path: Path, text: str) -> bool:
    """A `.xacro` file, or one whose <robot> declares the xacro namespace (as many ROS 2 `.urdf` do)."""
    return path.suffix == ".xacro" or bool(_DECLARES_XACRO.search(text[:65536]))


#: xacro keeps its state in module globals (the file stack, the macros, the `$(find)` we patch in):
#: one expansion at a time per process, whichever thread asks.
_XACRO_GLOBALS = threading.Lock()


def expand_xacro(path: Path, args: dict[str, str], find) -> str:
    """The URDF that xacro makes of `path` with `args` (xacro:arg values); `find(name)` answers
    `$(find name)`. A ValueError "FILE:LINE: message" for any xacro error."""
    import xacro
    from xacro import substitution_args

    def parse(inp, filename=None):  # every file xacro opens must be a regular file
        if inp is None:
            problem = regular_file_problem(Path(xacro.root_dir, filename))
            if problem:
                raise xacro.XacroException(f"{filename}: {problem}")
        return original_parse(inp, filename)

    with _XACRO_GLOBALS:
        original_parse = xacro.parse
        saved = (substitution_args._eval_find, substitution_args._eval_dict["find"])
        try:
            xacro.parse = parse
            substitution_args._eval_find = substitution_args._eval_dict["find"] = find
            document = xacro.process_file(str(path), mappings={k: str(v) for k, v in args.items()})
        except Exception as exc:  # xacro raises many kinds (XacroException, ExpatError, NameError, ...)
            raise ValueError(_xacro_error(path, exc, list(xacro.filestack or [str(path)]))) from None
        finally:
            xacro.parse = original_parse
            substitution_args._eval_find, substitution_args._eval_dict["find"] = saved
    root = document.documentElement
    if root.hasAttribute("xmlns:xacro"):
        root.removeAttribute("xmlns:xacro")
    return document.toxml()


def _xacro_error(path: Path, exc: Exception, files: list) -> str:
    """ "FILE:LINE: xacro: message" for an exception raised while expanding `path`."""
    where = Path(files[-1]) if files and files[-1] else path
    while isinstance(inner := getattr(exc, "exc", None), UnknownPackage):
        exc = inner  # our own message, as xacro wrapped it
    message = " ".join(str(exc).split()) or type(exc).__name__
    line = getattr(exc, "lineno", None) or _line_naming(where, message)
    return f"{where}{f':{line}' if line else ''}: xacro: {message}"


def _line_naming(path: Path, message: str) -> int | None:
    """The first line of `path` that holds a name the message quotes (xacro does not track lines)."""
    names = [n for n in re.findall(r"['\"]([^'\"]{1,100})['\"]", message)]
    with contextlib.suppress(OSError, ValueError):
        for number, line in enumerate(read_text(path, 1 << 24, "xacro file").splitlines(), 1):
            if any(name in line for name in names):
                return number
    return None


class UnknownPackage(ValueError):
    """`$(find NAME)` of a package nobody knows (its text names the places searched)."""


class PackageFinder:
    """Where `package://NAME` points: the `packages` map (absolute folders), then ROS_PACKAGE_PATH,
    then the nearest folder above `urdf` whose package.xml names NAME."""

    def __init__(self, packages: dict[str, str], urdf: Path):
        self.packages = packages
        self.urdf = urdf
        self.ros_path = [p for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]

    def find(self, name: str) -> Path | None:
        if name in self.packages:
            folder = Path(self.packages[name])
            return folder if folder.is_dir() else None
        for entry in map(Path, self.ros_path):
            for folder in (entry, entry / name):
                if package_name(folder) == name:
                    return folder
        for folder in self.urdf.absolute().parents:
            if package_name(folder) == name:
                return folder
        return None

    def searched(self, name: str) -> str:
        """The places `find(name)` looked, for an error message."""
        given = f"packages: {{{name}: ...}}" if name in self.packages else "packages: (no entry)"
        ros = (
            f"ROS_PACKAGE_PATH ({os.pathsep.join(self.ros_path)})"
            if self.ros_path
            else "ROS_PACKAGE_PATH (unset)"
        )
        return f"{given}, {ros}, and a package.xml above {self.urdf.name}"

    def xacro_find(self, name: str) -> str:
        """`$(find NAME)` for xacro: the package's folder, or an error naming the places searched."""
        folder = self.find(name)
        if folder is None:
            raise UnknownPackage(f"$(find {name}): no package {name!r} in {self.searched(name)}")
        return str(folder)


def package_name(folder: Path) -> str | None:
    """The <name> in folder/package.xml, or None (no such file, or not readable as one)."""
    manifest = folder / "package.xml"
    if not manifest.is_file():
        return None
    try:
        element = ET.fromstring(read_text(manifest, _PACKAGE_XML_BYTES, "package.xml")).find("name")
    except (ValueError, ET.ParseError):
        return None
    return element.text.strip() if element is not None and element.text else None


def package_root(path: Path) -> Path | None:
    """The nearest folder above `path` that holds a package.xml (the package it belongs to), or None."""
    return next((folder for folder in path.parents if (folder / "package.xml").is_file()), None)


def resolve_asset(name: str, urdf: Path, finder: PackageFinder, roots: list[Path]) -> Path:
    """The file an asset name of the URDF `urdf` means: package:// through `finder`, file:// as an
    absolute path, anything else relative to the URDF's folder. It must be a regular file whose real
    path (symlinks and `..` followed) lies under its package's folder or one of `roots`; else ValueError."""
    allowed = list(roots)
    if name.startswith("package://"):
        package, _, rest = name[len("package://") :].partition("/")
        folder = finder.find(package)
        if folder is None:
            raise ValueError(f"cannot resolve {name!r}: no package {package!r} in {finder.searched(package)}")
        path, allowed, where = folder / rest, [folder, *allowed], f"in package {package!r} at {folder}"
    elif name.startswith("file://"):
        path, where = Path(name[len("file://") :]), "an absolute name"
    elif "://" in name:
        raise ValueError(f"the URDF names {name!r}: only package://, file:// and relative names are read")
    else:
        path, where = urdf.parent / name, "relative to the URDF's folder"
    problem = regular_file_problem(path)
    if problem:
        missing = problem.startswith("no such file")
        raise ValueError(f"the URDF names {name!r}, which is not a file ({where})" if missing
                         else f"the URDF names {name!r}: {problem}")  # fmt: skip
    real = Path(os.path.realpath(path))
    if not any(real.is_relative_to(os.path.realpath(root)) for root in allowed):
        raise ValueError(
            f"the URDF names {name!r}, which resolves outside its package's folder and the scenario's "
            "folder: it is refused (copy it in, or name its package in packages:)"
        )
    return Path(os.path.normpath(path.absolute()))


def is_binary_stl(path: Path) -> bool:
    """Whether `path` (a regular file) is laid out as a binary STL: an 80-byte header, a triangle
    count n, then n records of 50 bytes. PyBullet reads no ASCII STL (it leaves the shape out)."""
    with open(path, "rb") as stream:
        head = stream.read(84)
    return len(head) == 84 and path.stat().st_size == 84 + 50 * int.from_bytes(head[80:84], "little")
