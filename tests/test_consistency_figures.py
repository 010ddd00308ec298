"""The Monte Carlo consistency figures (issue 22, item 7): a PDF with embedded fonts beside a 300-dpi
PNG, one column wide, as every other figure."""

from __future__ import annotations

from test_plots import PNG_SIGNATURE, made_up_trace, pdf_size_pt, png_size

from runner.analysis.consistency import ensemble
from runner.figures.consistency import write_consistency_figures
from runner.figures.style import DPI, FIGURE_SIZE


def test_consistency_figures_are_pdf_with_embedded_fonts_and_300_dpi_png(tmp_path):
    runs = [made_up_trace(0.1 * (1 + seed), robots=("ekf",), estimator=True, seconds=5).robot("ekf")
            for seed in range(3)]  # fmt: skip
    paths = write_consistency_figures(ensemble(runs), tmp_path)
    assert [p.name for p in paths] == ["ekf_nees.pdf", "ekf_nees.png", "ekf_nis.pdf", "ekf_nis.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in paths)  # nothing else
    for pdf in paths[::2]:
        content = pdf.read_bytes()
        assert content.startswith(b"%PDF-") and b"/FontFile2" in content  # TrueType, embedded
        assert round(pdf_size_pt(pdf)[0], 1) == round(FIGURE_SIZE[0] * 72, 1)
    for png in paths[1::2]:
        assert png.read_bytes()[:8] == PNG_SIGNATURE and png_size(png)[0] == round(FIGURE_SIZE[0] * DPI)
