"""Figures: PDF beside a 300-dpi PNG at one column's size, readable labels, fonts of at least 8 pt,
legends outside the axes, coincident curves told apart, disturbances and insets, degenerate traces."""

from __future__ import annotations

import csv
import io
import itertools
import math
import re
import struct

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.transforms import Bbox
from scipy.stats import chi2

from runner.analysis.metrics import compute_metrics
from runner.assets import BUNDLED_URDF
from runner.figures import REVIEW_NAMES as REVIEW_NAMES_LISTED
from runner.figures.labels import variant_label
from runner.figures.marks import add_inset, label_rows, zoom_end
from runner.figures.plots import held_text, write_comparison_figures, write_figures
from runner.figures.review import path_frame_errors, tick_step, time_ticks, wheel_limit
from runner.figures.style import DPI, FIGURE_SIZE
from runner.trace.record import COLUMNS, RobotTrace, Trace

KINDS = ["error_x", "error_y", "error_theta", "trajectory", "gain"]
NAMES = [f"{kind}.{fmt}" for kind in KINDS for fmt in ("pdf", "png")]
#: The reviewer's figures of a run with an EKF and disturbances (runner.figures.review), in file order:
#: all that the package lists (the report shows them in this order).
REVIEW = list(REVIEW_NAMES_LISTED)
REVIEW_NAMES = [f"{kind}.{fmt}" for kind in REVIEW for fmt in ("pdf", "png")]
#: What a comparison writes besides the compare_ figures of the KINDS (runner.figures.summary).
SUMMARY_NAMES = [f"compare_{kind}.{fmt}" for kind in ("difference", "iae_rms") for fmt in ("pdf", "png")] + [
    f"compare_table1.{fmt}" for fmt in ("pdf", "png", "csv", "md")
]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def made_up_trace(
    offset: float,
    robots: tuple[str, ...] = ("robot",),
    estimator: bool = False,
    seconds: float = 3.0,
    scenario: dict | None = None,
    events: tuple[dict, ...] = (),
) -> Trace:
    """Robots converging onto the unit circle from `offset` m outside it within ~2 s, at 10 Hz."""
    t = np.arange(round(seconds * 10)) * 0.1
    records = []
    for i, name in enumerate(robots):
        columns = COLUMNS + ("controller.g",)  # what the adaptive controller records (of it)
        data = np.zeros((len(t), len(columns)))
        radius = 1.0 + (offset + 0.1 * i) * np.exp(-3 * t)
        values = {
            "t": t,
            "x_ref": np.cos(t),
            "y_ref": np.sin(t),
            "theta_ref": t + math.pi / 2,
            "x": radius * np.cos(t),
            "y": radius * np.sin(t),
            "theta": t + math.pi / 2 - 0.1 * np.exp(-3 * t),
            "x_est": radius * np.cos(t) + 0.01 * t,
            "y_est": radius * np.sin(t),
            "controller.g": 2.0 + 28.0 * np.exp(-3 * t),
            "v_cmd": 0.3 + 0.5 * np.exp(-3 * t),
            "w_cmd": 0.3 * np.ones_like(t),
            "wl_cmd": 5.0 - 8.0 * np.exp(-3 * t),
            "wr_cmd": 7.0 + 8.0 * np.exp(-3 * t),
            "wl_motor": 5.0 - 7.0 * np.exp(-3 * t),
            "wr_motor": 7.0 + 7.0 * np.exp(-3 * t),
        }
        for column in ("P_xx", "P_xy", "P_yy", "P_tt", "P_xt", "P_yt"):  # the EKF's covariance, else none
            values[column] = np.full_like(
                t, (1e-4 if column in ("P_xx", "P_yy", "P_tt") else 0.0) if estimator else np.nan
            )
        for column, v in values.items():
            data[:, columns.index(column)] = v
        records.append(RobotTrace(name, data, columns))
    wheels = {"left_wheel_joint": "left_wheel_joint", "right_wheel_joint": "right_wheel_joint"}
    specs = [
        {"name": n, "color": [0.2 * i, 0.5, 0.8], "estimator": {"type": "ekf" if estimator else "truth"},
         "urdf": str(BUNDLED_URDF), **wheels, "path": {"type": "circle", "radius": 1.0},
         "controller": {"Ts": 0.1}}
        for i, n in enumerate(robots)
    ]  # fmt: skip
    metrics = {"settle_tolerance": 0.02, "g_settle_tolerance": 0.01}
    scenario = {
        "name": "made_up",
        "seed": 3,
        "duration": seconds,
        "robots": specs,
        "metrics": metrics,
        **(scenario or {}),
    }
    return Trace(scenario, tuple(records), events)


def table1(seconds: float = 3.0) -> list[tuple[str, Trace]]:
    """The six Table 1 variants, labelled with their slugs as the batch does; all converge alike, from
    offsets that differ by a centimetre."""
    cases = [(True, {"controller.mu": mu, "controller.g_init": g}) for mu in (0.1, 0.3) for g in (30.0, 40.0)]
    cases += [(False, {"controller.g_init": g}) for g in (30.0, 40.0)]
    out = []
    for i, (adaptive, variant) in enumerate(cases):
        slug = ("circle_adaptive" if adaptive else "circle_constant") + "".join(
            f"__{k.split('.')[-1]}={v:g}" for k, v in variant.items()
        )
        trace = made_up_trace(0.5 - 0.01 * i, seconds=seconds)  # the constant runs start nearest the path
        trace.scenario.update(name=slug, variant=variant)
        trace.scenario["robots"][0]["controller"]["adaptive"] = adaptive
        out.append((slug, trace))
    return out


EVENTS = (
    {"t": 8.0, "robot": "a", "kind": "push", "phase": "start", "label": "push 4.2 N s"},
    {"t": 18.0, "robot": "a", "kind": "force", "phase": "start", "label": "force 13 N"},
    {"t": 18.0, "robot": "b", "kind": "force", "phase": "start", "label": "force 13 N"},
    {"t": 21.0, "robot": "a", "kind": "force", "phase": "end", "label": "force 13 N ends"},
    {"t": 21.0, "robot": "b", "kind": "force", "phase": "end", "label": "force 13 N ends"},
    {"t": 0.0, "robot": "a", "kind": "link", "phase": "start", "label": "link 0.2 s"},
)


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """A two-robot run (odometry-like `a`, EKF-like `b`, 30 s, disturbances) and the six Table 1
    variants, drawn once: (paths written, the Figure objects saved by file name)."""
    figures: dict[str, Figure] = {}
    save = Figure.savefig

    def keep(self, path, **kwargs):
        figures[re.sub(r"^\.|\.partial-\d+$", "", path.name)] = self
        return save(self, path, **kwargs)

    folder = tmp_path_factory.mktemp("figures")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Figure, "savefig", keep)
        run = made_up_trace(0.5, robots=("a", "b"), estimator=True, seconds=30, events=EVENTS)
        paths = write_figures(run, folder / "run")
        paths += write_comparison_figures(table1(seconds=30), folder / "cmp")
    return paths, figures


def png_size(path) -> tuple[int, int]:
    return struct.unpack(">II", path.read_bytes()[16:24])


def pdf_size_pt(path) -> tuple[float, float]:
    box = re.search(rb"/MediaBox \[\s*0 0 ([\d.]+) ([\d.]+)\s*\]", path.read_bytes())
    return float(box.group(1)), float(box.group(2))


#: Figures of stacked panels (or a legend of many rows) are taller than one column's 2.4 in.
TALL = {"error_path", "commands", "estimation_error", "nees_nis", "disturbance_zoom", "compare_difference"}


def assert_files(paths, folder, names):
    """`paths` are `names` in `folder` and nothing else is there; PNGs and PDFs are what they say, one
    column wide (Table 1 as wide as its text needs) and, but for TALL ones, of one column's height
    (Table 1: as high as its rows)."""
    assert [p.name for p in paths] == names
    for path in paths:
        assert path.parent == folder
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == PNG_SIGNATURE and path.stat().st_size > 5000
            width, height = png_size(path)
            size = (round(FIGURE_SIZE[0] * DPI), round(FIGURE_SIZE[1] * DPI))
        elif path.suffix == ".pdf":
            assert path.read_bytes()[:5] == b"%PDF-"
            width, height = pdf_size_pt(path)
            width, height = round(width, 1), round(height, 1)
            size = (round(FIGURE_SIZE[0] * 72, 1), round(FIGURE_SIZE[1] * 72, 1))
        else:
            continue
        assert width == size[0] or path.stem == "compare_table1" and width > size[0], path.name
        assert height == size[1] or path.stem in TALL and height > size[1] or path.stem == "compare_table1", (
            path.name
        )
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)  # no temporary files left


def texts(figure: Figure) -> list[Text]:
    return [t for t in figure.findobj(Text) if t.get_visible() and t.get_text().strip()]


def legend_texts(figure: Figure) -> list[str]:
    return [t.get_text() for legend in figure.legends for t in legend.get_texts()]


def test_run_figures_are_pdf_and_300_dpi_png_one_column_wide(drawn):
    assert FIGURE_SIZE == (3.4, 2.4) and DPI == 300
    paths, _ = drawn
    run, compared = [p for p in paths if p.parent.name == "run"], [p for p in paths if p.parent.name == "cmp"]
    assert_files(run, run[0].parent, NAMES + REVIEW_NAMES)
    assert_files(compared, compared[0].parent, [f"compare_{n}" for n in NAMES] + SUMMARY_NAMES)


def test_every_text_is_at_least_8_pt_and_legends_sit_outside_the_axes(drawn):
    _, figures = drawn
    assert len(figures) == len(NAMES + REVIEW_NAMES) + 2 * len(NAMES) // 2 + 6  # each figure as PDF and PNG
    for name, figure in figures.items():
        assert min(t.get_fontsize() for t in texts(figure)) >= 8.0, name
        renderer = figure.canvas.get_renderer()
        assert not any(ax.get_legend() for ax in figure.axes), name
        assert len(figure.legends) == (0 if name.startswith(("compare_table1", "compare_iae_rms")) else 1), (
            name
        )
        for legend, ax in itertools.product(figure.legends, figure.axes):
            assert not legend.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer)), name


def test_labels_come_from_the_variant_not_the_slug(drawn):
    _, figures = drawn
    variants = table1()
    assert variant_label(variants[1][1].scenario) == "adaptive, μ = 0.1, g_init = 40"
    assert variant_label(variants[4][1].scenario) == "constant, g_init = 30"
    legend = legend_texts(figures["compare_error_x.png"])
    assert legend == ["adaptive, μ = 0.1", "adaptive, μ = 0.3", "constant", "g_init = 30", "g_init = 40"]
    title = "x error by controller, μ and g_init\nsame: circle R = 1 m, no link fault, seed 3"
    assert figures["compare_error_x.png"].axes[0].get_title() == title
    every = " ".join(t.get_text() for f in figures.values() for t in texts(f))
    assert "__" not in every and "comparison" not in every
    assert figures["compare_gain.png"].axes[0].get_ylabel() == "g (1/m²)"
    assert figures["gain.png"].axes[0].get_ylabel() == "g (1/m²)"


def test_comparisons_colour_by_one_factor_and_dash_by_another(drawn):
    _, figures = drawn
    lines = figures["compare_error_x.png"].axes[0].get_lines()
    lines = [line for line in lines if line.get_marker() != "None"]
    assert len(lines) == 6  # the curves (the zero line has no marker)
    by = {slug: line for (slug, _), line in zip(table1(), lines, strict=True)}
    style = {slug: (line.get_color(), line.get_linestyle(), line.get_marker()) for slug, line in by.items()}
    assert len(set(style.values())) == 6  # coincident curves stay distinguishable
    a30, a40 = style["circle_adaptive__mu=0.1__g_init=30"], style["circle_adaptive__mu=0.1__g_init=40"]
    c30 = style["circle_constant__g_init=30"]
    assert a30[0] == a40[0] and a30[1] != a40[1]  # same controller: same colour, g_init: other dash
    assert a30[1] == c30[1] and a30[0] != c30[0]
    markers = {slug: line.get_markevery() for slug, line in by.items()}
    assert len(set(markers.values())) == 6  # markers staggered, so none sits on another


def test_robots_of_a_run_differ_in_dash_and_marker_not_only_colour(drawn):
    _, figures = drawn
    lines = figures["gain.png"].axes[0].get_lines()
    assert lines[0].get_linestyle() != lines[1].get_linestyle()
    assert lines[0].get_marker() != lines[1].get_marker()
    assert legend_texts(figures["gain.png"]) == ["a", "b"]
    assert legend_texts(figures["trajectory.png"]) == ["reference", "a", "b", "believed"]


def test_the_reference_is_drawn_under_and_over_the_paths(drawn):
    _, figures = drawn
    ax = figures["trajectory.png"].axes[0]
    circle = np.cos(np.arange(300) * 0.1)
    reference = [line.get_zorder() for line in ax.get_lines() if np.allclose(line.get_xdata(), circle)]
    paths = [line.get_zorder() for line in ax.get_lines() if line.get_linestyle() == "-" and
             len(line.get_xdata()) == 300 and not np.allclose(line.get_xdata(), circle)]  # fmt: skip
    assert len(reference) == 2 and paths
    assert min(reference) < min(paths) and max(reference) > max(paths)


def test_disturbances_are_shaded_and_named_on_time_plots(drawn):
    _, figures = drawn
    figure = figures["error_y.png"]
    ax = figure.axes[0]
    spans = [p for p in ax.patches if p.get_alpha() == pytest.approx(0.15)]
    assert len(spans) == 1  # robots a and b share the force's window
    assert (spans[0].get_x(), spans[0].get_width()) == pytest.approx((18.0, 3.0))
    assert any(list(line.get_xdata()) == [8.0, 8.0] for line in ax.get_lines())
    names = [t.get_text() for t in texts(figure)]
    assert "push 4.2 N s" in names and "force 13 N" in names
    assert "link 0.2 s" not in names  # acting the whole run: nothing to mark


def kept_figures(trace: Trace, folder, monkeypatch) -> dict[str, Figure]:
    """write_figures(trace) into folder; the PNGs' Figure objects by file stem."""
    kept, save = {}, Figure.savefig

    def keep(self, path, **kwargs):
        if path.name.endswith(".png") or ".png." in path.name:
            kept[path.name.lstrip(".").split(".")[0]] = self
        return save(self, path, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    write_figures(trace, folder)
    return kept


def insets(figure: Figure) -> list:
    """The inset of the main axes (the disturbances' top axis is the other child)."""
    return [a for a in figure.axes[0].child_axes if a.get_xlim()[1] < 3.0]


def test_an_inset_zooms_on_the_first_seconds_only_when_the_rest_is_flat(drawn, tmp_path, monkeypatch):
    pushed = kept_figures(made_up_trace(0.5, seconds=30, events=EVENTS[:1]), tmp_path, monkeypatch)
    assert len(insets(pushed["error_y"])) == 1
    _, figures = drawn
    assert insets(figures["error_y.png"]) == []  # every place would hide the force's window (18-21 s)
    t = np.arange(300) * 0.1
    assert zoom_end([(t, np.exp(-3 * t))]) == pytest.approx(1.5 * 1.0, abs=0.2)
    assert zoom_end([(t, np.sin(t))]) is None  # the action spans the whole plot
    assert zoom_end([(t[:1], t[:1])]) is None


@pytest.mark.parametrize("ticks", [0, 1])
def test_a_run_that_diverged_at_t_0_still_gets_its_figures(tmp_path, ticks, monkeypatch):
    said, save = [], Figure.savefig

    def note_then_save(self, path, **kwargs):
        said.append(any(t.get_text() == "no control tick recorded" for t in texts(self)))
        return save(self, path, **kwargs)

    monkeypatch.setattr(Figure, "savefig", note_then_save)
    trace = made_up_trace(0.5, robots=("a", "b"), estimator=True, seconds=ticks / 10)
    trace = Trace(trace.scenario, trace.robots, trace.events, "robot 'a' left the bounds at t = 0.00 s")
    assert all(len(r.data) == ticks for r in trace.robots)
    written = write_figures(trace, tmp_path / "run")
    assert_files(
        written, tmp_path / "run", NAMES + [n for n in REVIEW_NAMES if ticks and "disturbance" not in n]
    )
    assert said[:10] == [ticks == 0] * 10
    if ticks == 0:
        paths = write_comparison_figures([("x", trace), ("y", made_up_trace(0.2))], tmp_path / "cmp")
        assert_files(paths, tmp_path / "cmp", [f"compare_{n}" for n in NAMES] + SUMMARY_NAMES)


def test_figures_are_reproducible_and_replace_older_files(drawn, tmp_path):
    paths, _ = drawn
    (tmp_path / "gain.png").write_bytes(b"old")
    run = made_up_trace(0.5, robots=("a", "b"), estimator=True, seconds=30, events=EVENTS)
    again = write_figures(run, tmp_path)
    assert [p.read_bytes() for p in again] == [p.read_bytes() for p in paths[: len(again)]]


def test_a_divergence_at_t_0_keeps_its_reason_and_gets_its_figures(tmp_path, capsys):
    from runner.cli import main

    scenario = tmp_path / "away.yaml"
    scenario.write_text(
        "name: away\nduration: 1\nrobot: {initial_pose: {x: 1.3, y: 0.0, theta: 1.57}}\n"
        "path: {type: circle, radius: 1.0, period: 20}\nguards: {bounds: 1.0}\n"
    )
    assert main([str(scenario), "--out", str(tmp_path / "out"), "--no-video"]) == 1
    out = capsys.readouterr().out
    assert "left the bounds" in out and "at t = 0.00 s" in out and "IndexError" not in out
    assert {f"{kind}.{fmt}" for kind in KINDS for fmt in ("pdf", "png")} <= {
        p.name for p in (tmp_path / "out" / "away").iterdir()
    }


# The reviewer's figures (runner.figures.review), disturbance names, insets, and what comparisons hold.


def drawn_lines(ax) -> list[np.ndarray]:
    return [np.asarray(line.get_xydata()) for line in ax.get_lines()]


def horizontal_levels(ax) -> set[float]:
    """The y of every horizontal line (two points, or more all at one y) of `ax`, rounded."""
    return {round(float(xy[0, 1]), 6) for xy in drawn_lines(ax) if len(xy) and np.ptp(xy[:, 1]) == 0}


def test_reviewer_figures_without_an_estimator_leave_out_the_covariance_ones(tmp_path):
    run = made_up_trace(0.5, robots=("a",), seconds=30)
    names = [
        n for n in REVIEW_NAMES if not n.startswith(("estimation_error", "nees_nis", "disturbance_zoom"))
    ]
    assert_files(write_figures(run, tmp_path), tmp_path, NAMES + names)


def test_the_path_frame_splits_the_error_along_and_across_the_reference():
    run = made_up_trace(0.5, seconds=3)  # outside the circle at the reference's angle: across, not along
    along, cross, heading = path_frame_errors(run.robots[0])
    radius = np.hypot(run.robots[0]["x"], run.robots[0]["y"])
    assert np.allclose(along, 0.0, atol=1e-12)
    assert np.allclose(cross, radius - 1.0)  # the reference is on the robot's left (the centre's side)
    assert np.allclose(heading, 0.1 * np.exp(-3 * run.robots[0]["t"]))


def test_commands_are_drawn_against_the_wheel_speed_limit_of_the_model(drawn):
    _, figures = drawn
    v, w, wheels = figures["commands.png"].axes
    limit, radius = wheel_limit(made_up_trace(0.5).scenario["robots"][0])
    assert limit > 0 and radius > 0
    assert {round(limit, 6), round(-limit, 6)} <= horizontal_levels(wheels)
    assert {round(limit * radius, 6), round(-limit * radius, 6)} <= horizontal_levels(v)
    columns = [xy[:, 1] for xy in drawn_lines(wheels) if len(xy) == 300]
    run = made_up_trace(0.5, robots=("a", "b"), estimator=True, seconds=30)
    expected = [run.robots[i][c] for i in range(2) for c in ("wl_cmd", "wr_cmd", "wl_motor", "wr_motor")]
    assert len(columns) == 8 and all(np.allclose(a, b) for a, b in zip(columns, expected, strict=True))


def test_the_estimation_error_has_its_two_sigma_band_and_nees_its_chi_square_bounds(drawn):
    _, figures = drawn
    band = figures["estimation_error.png"].axes[0].collections[0].get_paths()[0].vertices[:, 1]
    assert band.max() == pytest.approx(2 * math.sqrt(1e-4)) and band.min() == pytest.approx(
        -2 * math.sqrt(1e-4)
    )
    nees = figures["nees_nis.png"].axes[0]
    low, high = chi2.ppf([0.025, 0.975], 3)
    assert {round(low, 6), round(high, 6)} <= horizontal_levels(nees)
    assert nees.get_yscale() == "log"
    assert [t.get_text() for t in figures["nees_nis.png"].axes[1].texts] == ["not recorded"]  # no fix NIS


def test_each_disturbance_window_gets_a_zoom_on_the_error_around_it(drawn):
    _, figures = drawn
    axes = figures["disturbance_zoom.png"].axes
    assert [ax.get_title() for ax in axes] == ["push 4.2 N s at 8 s", "force 13 N at 18 s"]
    assert axes[0].get_xlim() == pytest.approx((7.0, 11.0)) and axes[1].get_xlim() == pytest.approx(
        (17.0, 24.0)
    )


def test_the_trajectory_has_same_time_ticks_joined_and_distinct_start_and_end(drawn):
    _, figures = drawn
    ax = figures["trajectory_time.png"].axes[0]
    assert tick_step(29.9) == 5.0 and ax.get_title() == "trajectory, a tick every 5 s"
    run = made_up_trace(0.5, robots=("a", "b"), estimator=True, seconds=30)
    ticks = list(time_ticks(run.robots[0]["t"], 5.0))
    assert ticks == [0, 50, 100, 150, 200, 250]
    joins = [xy for xy in drawn_lines(ax) if len(xy) == 2 and ax.get_lines()[0].get_linestyle() != "None"]
    robot = run.robots[0]
    for k in ticks:  # reference and truth of one instant, joined
        assert any(
            np.allclose(xy, [[robot["x_ref"][k], robot["y_ref"][k]], [robot["x"][k], robot["y"][k]]])
            for xy in joins
        )
    marks = {
        line.get_marker(): line.get_xydata()[0] for line in ax.get_lines() if line.get_marker() in ("^", "s")
    }
    assert set(marks) == {"^", "s"}
    starts = [line.get_xydata()[0] for line in ax.get_lines() if line.get_marker() == "^"]
    ends = [line.get_xydata()[0] for line in ax.get_lines() if line.get_marker() == "s"]
    assert np.allclose(starts, [[r["x"][0], r["y"][0]] for r in run.robots])
    assert np.allclose(ends, [[r["x"][-1], r["y"][-1]] for r in run.robots])


CROWDED = (
    {"t": 8.0, "robot": "a", "kind": "push", "phase": "start", "label": "push 4.2 N s"},
    {"t": 8.6, "robot": "a", "kind": "push", "phase": "start", "label": "push 1 N s"},
    {"t": 9.2, "robot": "a", "kind": "slip", "phase": "start", "label": "slip patch 0.3"},
    {"t": 9.8, "robot": "a", "kind": "slip", "phase": "end", "label": "slip patch ends"},
    {"t": 10.0, "robot": "a", "kind": "force", "phase": "start", "label": "force 13 N"},
    {"t": 12.0, "robot": "a", "kind": "force", "phase": "end", "label": "force 13 N ends"},
)


def test_disturbance_names_are_all_shown_and_never_overlap(tmp_path, monkeypatch):
    figure = kept_figures(made_up_trace(0.5, seconds=20, events=CROWDED), tmp_path, monkeypatch)["error_x"]
    renderer = figure.canvas.get_renderer()
    (top,) = [
        ax for ax in figure.axes[0].child_axes if any("push" in t.get_text() for t in ax.get_xticklabels())
    ]
    names = [t for t in top.get_xticklabels() if t.get_text().strip()]
    assert [t.get_text().strip() for t in names] == [
        "push 4.2 N s",
        "push 1 N s",
        "slip patch 0.3",
        "force 13 N",
    ]
    line = names[0].get_window_extent(renderer).height / (names[0].get_text().count("\n") + 1)
    boxes = []
    for t in names:  # the drawn line of a name lifted by trailing line breaks is its top one
        box = t.get_window_extent(renderer)
        boxes.append(Bbox([[box.x0, box.y1 - line], [box.x1, box.y1]]))
    assert len({round(b.y0) for b in boxes}) > 1  # crowded: some were lifted to a second row
    for a, b in itertools.combinations(boxes, 2):
        assert not a.overlaps(b), (a, b)
    title = figure.axes[0].title.get_window_extent(renderer)
    assert not any(b.overlaps(title) for b in boxes)
    assert label_rows([(0, 10), (5, 15), (20, 30), (12, 18)], gap=1) == [0, 1, 0, 0]


def test_an_inset_hides_no_point_of_the_curves(tmp_path, monkeypatch):
    run = made_up_trace(0.5, robots=("a", "b"), seconds=30, events=EVENTS[:1])
    figure = kept_figures(run, tmp_path, monkeypatch)["error_y"]
    ax = figure.axes[0]
    (inset,) = insets(figure)
    box = inset.get_window_extent(figure.canvas.get_renderer())
    curves = [line for line in ax.get_lines() if line.get_marker() != "None"]
    assert len(curves) == 2
    for line in curves:
        xy = line.get_xydata()
        middles = (xy[1:] + xy[:-1]) / 2  # the segments too
        points = ax.transData.transform(np.concatenate([xy, middles]))
        inside = (
            (points[:, 0] >= box.x0)
            & (points[:, 0] <= box.x1)
            & (points[:, 1] >= box.y0)
            & (points[:, 1] <= box.y1)
        )
        assert not inside.any()


def test_no_inset_where_every_place_would_hide_a_curve():
    figure = Figure()
    ax = figure.add_subplot()
    t = np.arange(300) * 0.1
    y = np.where(t < 3, np.exp(-3 * t), 0.5 + 0.5 * np.sin(3 * t))  # sweeps the right half's full height
    ax.plot(t, y)
    assert add_inset(ax, [(t, y)]) is None
    assert add_inset(ax, [(t, np.exp(-3 * t))]) is not None


def test_comparison_titles_are_distinct_and_name_what_is_held(drawn):
    _, figures = drawn
    titles = [figures[f"compare_{kind}.png"].axes[0].get_title() for kind in KINDS]
    assert len(set(titles)) == len(titles)
    assert all(t.endswith("\nsame: circle R = 1 m, no link fault, seed 3") for t in titles)
    other = made_up_trace(0.5, scenario={"seed": 4, "disturbances": [{"type": "link", "latency": 0.2}]})
    assert held_text([made_up_trace(0.5), other]) == "same: circle R = 1 m, links differ, seeds differ"
    assert held_text([other, other]) == "same: circle R = 1 m, link 200 ms, seed 4"


def test_table1_difference_and_bars_hold_the_metrics_of_metrics_json(drawn):
    paths, figures = drawn
    folder = next(p.parent for p in paths if p.name == "compare_table1.csv")
    variants = table1(seconds=30)
    metrics = [compute_metrics(trace)["robots"]["robot"] for _, trace in variants]  # as metrics.json has them
    rows = list(csv.DictReader(io.StringIO((folder / "compare_table1.csv").read_text())))
    assert [r["case"] for r in rows][::5] == ["adaptive, μ = 0.1, g_init = 30", "constant, g_init = 40"]
    for row, m in zip(rows, metrics, strict=True):
        for key in (
            "rms_position_error",
            "iae_position_error",
            "settling_time",
            "g_final",
            "g_settling_time",
        ):
            assert (float(row[key]) if row[key] else None) == m[key]
    markdown = (folder / "compare_table1.md").read_text().splitlines()
    assert markdown[0] == "| case | rms error (cm) | IAE (m s) | settling (s) | g final | g settles (s) |"
    first = metrics[0]
    assert markdown[2] == (
        f"| adaptive, μ = 0.1, g_init = 30 | {100 * first['rms_position_error']:.2f} | "
        f"{first['iae_position_error']:.3f} | {first['settling_time']:.1f} | {first['g_final']:.2f} | "
        f"{first['g_settling_time']:.1f} |"
    )
    # Bars: IAE per variant, each adaptive one's percentage against the constant run of its g_init.
    iae = figures["compare_iae_rms.png"].axes[0]
    assert [p.get_width() for p in iae.patches] == pytest.approx([m["iae_position_error"] for m in metrics])
    reference = [4, 5, 4, 5, 4, 5]
    expected = [f"{100 * (m['iae_position_error'] / metrics[r]['iae_position_error'] - 1):+.2f} %" for m, r in
                zip(metrics, reference, strict=True)][:4] + ["ref.", "ref."]  # fmt: skip
    assert [t.get_text().strip() for t in iae.texts] == expected
    assert len(set(expected[:4])) == 4  # the variants differ, and the bars say by how much
    # The difference: |e| of each adaptive variant minus that of the constant run of its g_init (cm).
    difference = [
        line for line in figures["compare_difference.png"].axes[0].get_lines() if len(line.get_xdata()) > 2
    ]
    error = [np.hypot(r["x_ref"] - r["x"], r["y_ref"] - r["y"]) for r in (t.robots[0] for _, t in variants)]
    assert len(difference) == 4
    for line, i in zip(difference, range(4), strict=True):
        assert np.allclose(line.get_ydata(), 100 * (error[i] - error[reference[i]]))
    assert "constant g, same g_init" in figures["compare_difference.png"].axes[0].get_title()
