"""Writing a run's results folder, all or nothing, and only over a folder the runner wrote.

Everything is written into a hidden staging folder beside the target and swapped in by renames
when complete, so an interrupted run never leaves a half-written file or a mix of two runs. A batch
leaves each run's folder staged and swaps it in itself as it reports the run (`commit`), so that a
stop never leaves a folder the batch did not report.

Every folder the runner writes (a run's, the batch's report, comparison figures, a consistency
report) holds the marker file MARKER. A folder is replaced, or written into, only when it is
absent, empty, marked, or a results folder of a version before the marker (`LEGACY`); any other
folder is a user's and is refused (`folder_refusal`), so that a name such as `paper` or `runner`
with `--out .` never takes the place of sources.
"""

from __future__ import annotations

import errno
import json
import os
import re
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import yaml

from runner._version import VERSION as __version__
from runner.lifetime import process_gone
from runner.run_info import RunInfo
from runner.trace.portable import portable_argv, portable_scenario
from runner.trace.record import Trace
from runner.trace.tum import write_tum

#: The marker file of a folder the runner wrote: JSON with the runner's version and the folder's kind.
MARKER = ".runner-results"
KINDS = ("run", "report", "comparison", "consistency")
#: What a folder of each kind always held before the marker existed (0.1): such folders are
#: recognised as results, so that an upgrade does not refuse them forever. Comparison folders held
#: only `compare_*` figures.
LEGACY = {
    "run": ("metrics.json", "trace.npz", "scenario.resolved.yaml"),
    "report": ("index.html", "rows.json"),
    "consistency": ("consistency.json",),
}

#: A staging leftover beside a results folder or file: `.NAME.partial-PID` or `.NAME.old-PID`.
_STAGING = re.compile(r"^\.(?P<name>.+)\.(?P<stage>partial|old)-(?P<pid>[0-9]+)$")


def remove_stale_staging(out_root: Path) -> list[str]:
    """Remove the staging leftovers in `out_root` whose writing process is gone; returns their names."""
    removed = []
    for entry in sorted(Path(out_root).iterdir()) if Path(out_root).is_dir() else ():
        match = _STAGING.match(entry.name)
        if match is None or not process_gone(int(match["pid"])):
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
        removed.append(entry.name)
    return removed


def mark(folder: Path, kind: str) -> None:
    """Write the marker that makes `folder` one the runner may replace (see `folder_refusal`)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS} (got {kind!r})")
    content = json.dumps({"runner": __version__, "kind": kind}) + "\n"
    write_atomically(Path(folder) / MARKER, lambda tmp: tmp.write_text(content, encoding="utf-8"))


def folder_refusal(folder: Path) -> str | None:
    """Why the runner may not replace or write into `folder`, or None: it is absent, an empty
    folder, a marked one, or a results folder of an earlier version (LEGACY)."""
    folder = Path(folder)
    if not os.path.lexists(folder):
        return None
    if folder.is_symlink() or not folder.is_dir():
        return "it is not a folder the runner wrote (a file or a link)"
    if (folder / MARKER).is_file() and not (folder / MARKER).is_symlink():
        return None
    entries = {entry.name: entry for entry in folder.iterdir()}
    if not entries or _legacy(entries):
        return None
    return f"it is not a results folder of the runner (it has no {MARKER} marker)"


def _legacy(entries: dict[str, Path]) -> bool:
    """Whether a folder's entries are those of a results folder written before the marker."""
    files = {name for name, path in entries.items() if path.is_file() and not path.is_symlink()}
    if any(set(needed) <= files for needed in LEGACY.values()):
        return True
    return set(entries) == files and all(name.startswith("compare_") for name in files)


def claim(folder: Path, kind: str) -> Path:
    """Make `folder` (a folder of `kind` the runner writes into) and mark it; FileExistsError
    naming it when it is someone else's (`folder_refusal`)."""
    refusal = folder_refusal(folder)
    if refusal:
        raise FileExistsError(errno.EEXIST, f"will not write into {folder}/: {refusal}", str(folder))
    Path(folder).mkdir(parents=True, exist_ok=True)
    mark(folder, kind)
    return Path(folder)


def write_atomically(path: Path, write: Callable[[Path], object]) -> None:
    """Call write(temporary path) and rename the result onto `path` once it returned."""
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_results(
    out_dir: Path,
    trace: Trace,
    metrics: dict,
    run_info: RunInfo,
    extras: Callable[[Path], None] | None = None,
    staged: bool = False,
) -> Path:
    """Write the results folder `out_dir` (replacing an older one) and return it; with `staged`, leave
    it whole in its staging folder and return that (`commit` swaps it in).

    `extras(folder)` may add files (video, figures), and entries to `run_info`, before the folder is
    swapped in. The folder is portable: it names no absolute path (see runner.trace.portable).
    """
    with _staged(Path(out_dir), "run", keep=staged) as staging:
        scenario = portable_scenario(trace.scenario, staging)
        trace.write_csv(staging / "timeseries.csv")
        replace(trace, scenario=scenario).save_npz(staging / "trace.npz")
        write_tum(trace, staging / "tum")
        _write_json(staging / "metrics.json", metrics)
        if trace.detail is not None:  # a plug-in's traceback: the failure's one line says where to look
            (staging / "traceback.txt").write_text(trace.detail, encoding="utf-8")
        with open(staging / "scenario.resolved.yaml", "w", encoding="utf-8") as out:
            yaml.safe_dump(scenario, out, sort_keys=False)
        if extras is not None:
            extras(staging)
        _write_json(
            staging / "run.json", run_info.as_json()
        )  # last: extras may add to it (the video's timing)
    return staging if staged else Path(out_dir)


def commit(staging: Path) -> Path:
    """Swap in the results folder left whole in `staging` by `write_results(..., staged=True)` (in this
    process or another) and return its path; FileExistsError, `staging` removed, when the folder it
    would replace is not the runner's (one made after the run began)."""
    match = _STAGING.match(staging.name)
    if match is None or match["stage"] != "partial":
        raise ValueError(f"not a staging folder: {staging}")
    out_dir = staging.with_name(match["name"])
    refusal = folder_refusal(out_dir)
    if refusal:
        shutil.rmtree(staging, ignore_errors=True)
        raise FileExistsError(errno.EEXIST, f"will not replace {out_dir}/: {refusal}", str(out_dir))
    _swap_in(staging, out_dir)
    return out_dir


def discard_staged(out_dir: Path) -> None:
    """Remove what this process staged for `out_dir` (a run stopped before the batch committed it)."""
    shutil.rmtree(_staging(Path(out_dir)), ignore_errors=True)


def write_folder(out_dir: Path, files: dict[str, bytes], argv: list[str] | None = None) -> Path:
    """Write the results folder `out_dir` from its files ({relative POSIX path: bytes}, as a run made
    elsewhere wrote them: see runner.batch.ray_backend), staged and swapped in as `write_results` does.

    With `argv`, run.json records that command line (the one that asked for the run) instead of the
    one of the process that ran it.
    """
    with _staged(Path(out_dir), "run") as staging:
        for name, content in files.items():
            parts = Path(name).parts
            if Path(name).is_absolute() or ".." in parts or not parts:
                raise ValueError(f"a results file outside its folder: {name!r}")
            path = staging.joinpath(*parts)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(content)
        if argv is not None and "run.json" in files:
            info = json.loads(files["run.json"])
            _write_json(staging / "run.json", {**info, "argv": portable_argv(argv)})
    return Path(out_dir)


def folder_files(folder: Path) -> dict[str, bytes]:
    """Every file under `folder` with its bytes, by relative POSIX path (what `write_folder` takes)."""
    folder = Path(folder)
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def _staging(out_dir: Path) -> Path:
    return out_dir.with_name(f".{out_dir.name}.partial-{os.getpid()}")


@contextmanager
def _staged(out_dir: Path, kind: str, keep: bool = False) -> Iterator[Path]:
    """A hidden staging folder beside `out_dir` (marked as `kind`), swapped in for it when the block
    completes (with `keep`, left whole for `commit`) and removed otherwise, so an interrupted write
    never leaves a half folder that looks whole. A folder that is not the runner's is not replaced:
    FileExistsError, before any writing."""
    refusal = folder_refusal(out_dir)
    if refusal:
        raise FileExistsError(errno.EEXIST, f"will not replace {out_dir}/: {refusal}", str(out_dir))
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = _staging(out_dir)
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    whole = False
    try:
        mark(staging, kind)
        yield staging
        if not keep:
            _swap_in(staging, out_dir)
        whole = keep
    finally:
        if not whole:
            shutil.rmtree(staging, ignore_errors=True)


def _swap_in(staging: Path, target: Path) -> None:
    old = target.with_name(f".{target.name}.old-{os.getpid()}")
    if os.path.lexists(target):
        os.replace(target, old)
    os.replace(staging, target)
    shutil.rmtree(old, ignore_errors=True)


def _write_json(path: Path, content: dict) -> None:
    with open(path, "w", encoding="utf-8") as out:
        json.dump(content, out, indent=2, sort_keys=True, allow_nan=False)
        out.write("\n")


def simulated_time(trace: Trace, duration: float) -> float:
    """Simulated time of a run, s: `duration`, or up to the tick that tripped a divergence guard.

    That tick was not recorded: it is the earliest of the robots' next ticks after their last recorded one
    (the last recorded one for a scenario that names no controller period).
    """
    if trace.failure is None:
        return duration
    specs = trace.scenario["robots"]
    return min(
        float(robot["t"][-1]) + spec.get("controller", {}).get("Ts", 0.0) if len(robot.data) else 0.0
        for robot, spec in zip(trace.robots, specs, strict=True)
    )


def ended_early(trace: Trace) -> tuple[float, str] | None:
    """(simulated end s, "diverged" or "plug-in failed") of a run that ended early; None for a whole
    run. Told apart by the failure's text, as trace.npz keeps no more of it."""
    if trace.failure is None:
        return None
    end = simulated_time(trace, float(trace.scenario["duration"]))
    return end, "plug-in failed" if " raised " in trace.failure else "diverged"
