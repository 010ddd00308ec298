"""Every figure a batch writes is in its report (issue 22, items 4 and 7): a run's paper and reviewer
figures, a comparison's overlaid and summary figures (Table 1's CSV and Markdown linked), and the
Monte Carlo consistency figures, each PNG shown with its PDF linked."""

from __future__ import annotations

from urllib.parse import quote

from test_html_report import GROUP

from runner.cli import main
from runner.figures import COMPARISON_FIGURES, RUN_FIGURES

KICKED = GROUP + "disturbances: [{type: push, at: 0.5, impulse: [0.5, 0.0, 0.0]}]\n"


def test_every_figure_file_of_a_batch_is_shown_or_linked_in_its_report(tmp_path):
    (tmp_path / "grp.yaml").write_text(KICKED)
    out = tmp_path / "out"
    assert main([str(tmp_path / "grp.yaml"), "--out", str(out), "--no-video", "--jobs", "1"]) == 0
    page = (out / "report" / "index.html").read_text(encoding="utf-8")
    # what the report shows: each variant's first seed (the spread covers the others), the comparison
    # and the consistency of each variant
    folders = [out / f"grp__mu={mu}__seed=7" for mu in ("0.1", "0.3")] + [out / "compare-grp"]
    folders += [out / f"grp__mu={mu}__consistency" for mu in ("0.1", "0.3")]
    pngs = [p for folder in folders for p in folder.glob("*.png")]
    written = [
        f for p in pngs for f in (p.with_suffix(s) for s in (".png", ".pdf", ".csv", ".md")) if f.is_file()
    ]
    expected = {"error_norm", "disturbance_zoom", "nees_nis", "compare_iae_rms", "robot_nees", "robot_nis"}
    assert expected <= {p.stem for p in written}
    for path in written:
        link = "../" + quote(str(path.relative_to(out)))
        attribute = "src" if path.suffix == ".png" else "href"
        assert f'{attribute}="{link}"' in page, path.relative_to(out)
    run_figures = [p.stem for p in sorted((out / "grp__mu=0.1__seed=7").glob("*.png"))]
    shown = [stem for stem in RUN_FIGURES if stem in run_figures]  # the report's reading order
    assert sorted(shown) == sorted(run_figures)
    first = page.index('id="s0"')
    assert [page.index(f"/{stem}.png", first) for stem in shown] == sorted(
        page.index(f"/{stem}.png", first) for stem in shown
    )
    assert set(COMPARISON_FIGURES) == {p.stem for p in (out / "compare-grp").glob("*.png")}
