"""The report of a synthetic run: every referenced PNG exists and is a real picture."""

from __future__ import annotations

import re
from html.parser import HTMLParser

import numpy as np
import pytest
from matplotlib.image import imread
from report_run import DETECT_T_S, write_synthetic_run

from bench.recording import RunFolder
from bench.report import build_report
from bench.report.decimate import envelope

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class _Images(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.sources: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "img":
            self.sources.extend(value for name, value in attrs if name == "src" and value)


def _image_sources(html: str) -> list[str]:
    parser = _Images()
    parser.feed(html)
    return parser.sources


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunFolder, str]:
    folder = write_synthetic_run(tmp_path_factory.mktemp("report") / "run")
    (folder.path / "plot-stale.png").write_bytes(PNG_SIGNATURE)  # from an older build
    report = build_report(folder.path)
    assert report == folder.report_path
    return folder, report.read_text(encoding="utf-8")


def test_every_referenced_png_exists_and_is_a_real_image(built: tuple[RunFolder, str]) -> None:
    folder, html = built
    sources = _image_sources(html)
    assert {
        "plot-responses-longitudinal.png",
        "plot-responses-lateral.png",
        "plot-surfaces.png",
        "plot-lanes.png",
        "plot-latency.png",
        "plot-transients.png",
    } == set(sources)
    for source in sources:
        assert "/" not in source  # relative, beside the page
        path = folder.path / source
        assert path.read_bytes()[:8] == PNG_SIGNATURE, source
        pixels = imread(path)
        height, width = pixels.shape[:2]
        assert width >= 400 and height >= 200, source
        assert float(np.std(pixels[..., :3])) > 0.01, f"{source} is blank"
    assert not (folder.path / "plot-stale.png").exists()
    assert sorted(path.name for path in folder.plot_paths()) == sorted(sources)


def test_page_tables_show_verdict_criteria_timing_latency_events(
    built: tuple[RunFolder, str],
) -> None:
    _, html = built
    assert 'class="verdict fail"' in html
    assert "synthetic_pitch" in html and "lockstep" in html
    criteria = re.search(r"<h2>Criteria</h2>(.*?)</table>", html, re.S)
    assert criteria is not None
    assert re.search(r"short_period_damping</td>.*?class=\"ok\">pass", criteria.group(1))
    assert re.search(r"detection_time_s</td>.*?class=\"bad\">FAIL", criteria.group(1))
    assert '<td>overruns</td><td class="num">3</td>' in html
    assert "<td>can_A</td><td>received</td>" in html and "<td>mavlink</td>" in html
    assert "<td>can_A</td><td>applied</td>" in html
    assert "<td>mavlink</td><td>applied</td>" not in html  # only what the summary holds
    assert "fault_injected" in html and "lane_failed" in html
    assert "miscompare &lt;b&gt;&amp;&lt;/b&gt;" in html  # event text is escaped
    assert f"{DETECT_T_S:.4g}" in html
    assert "damping_without_sas" in html
    assert 'class="notes"' not in html  # a complete folder has nothing to warn about
    assert 'href="signals.csv"' in html and 'href="events.jsonl"' in html


def test_envelope_decimation_keeps_every_peak() -> None:
    t = np.arange(100_000, dtype=np.float64)
    y = np.sin(t / 500.0)
    y[54_321] = 40.0
    y[77_777] = -25.0
    y[10_000:10_100] = np.nan
    td, yd = envelope(t, y, max_points=1000)
    assert len(td) <= 1000 + 200
    assert np.nanmax(yd) == 40.0 and np.nanmin(yd) == -25.0
    assert np.all(np.diff(td) > 0)  # still in time order
    short_t, short_y = envelope(t[:10], y[:10], max_points=1000)
    assert np.array_equal(short_t, t[:10]) and np.array_equal(short_y, y[:10])
