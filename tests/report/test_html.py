from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from evorob.errors import EvorobError
from evorob.evolve.testproblems import DemoConfig
from evorob.report.html import build_report, discover
from evorob.stats import per_generation_band, per_generation_mean_sem, summarize
from evorob.sweep import run_sweep

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


def test_summarize_matches_t_interval():
    s = summarize([1.0, 2.0, 3.0, 4.0])
    assert s.n == 4 and s.mean == 2.5
    assert s.std == pytest.approx(1.2909944)
    # t(0.975, 3) = 3.182446
    assert s.high - s.mean == pytest.approx(3.182446 * 1.2909944 / 2, rel=1e-5)
    assert s.mean - s.low == pytest.approx(s.high - s.mean)
    assert s.text("{:.2f}") == "2.50 ± 1.29 [0.45, 4.55] (n=4)"
    assert summarize([float("nan"), 2.0, None]).n == 1
    assert summarize([]).text() == "–"
    assert summarize([3.0, 3.0, 3.0]).text() == "3 ± 0 [3, 3] (n=3)"


def test_two_seeds_give_a_range_not_an_interval():
    # The quick demo's soccer goals: with n = 2 a t-interval was "[-72.9, 105]" of 30.
    s = summarize([10.0, 22.0])
    assert not s.has_interval and np.isnan(s.low) and np.isnan(s.high)
    assert (s.minimum, s.maximum) == (10.0, 22.0)
    assert s.text("{:.1f}") == "16.0 (range 10.0–22.0, n=2)"
    assert "[" not in s.text()
    assert summarize([5.0]).text() == "5 (n=1)"
    assert summarize([1.0, 2.0, 3.0]).has_interval


def test_per_generation_band_only_where_three_curves_reach():
    mean, low, high = per_generation_band([[1, 2, 3], [3, 4, 5], [5, 6]])
    assert list(mean) == [3, 4, 4]
    assert np.all(np.isfinite(low[:2])) and np.all(low[:2] < mean[:2])
    assert np.isnan(low[2]) and np.isnan(high[2])  # two curves reach generation 2
    mean, sem = per_generation_mean_sem([[1, 2, 3], [3, 4]])
    assert list(mean) == [2, 3, 3]
    assert sem[0] == pytest.approx(1.0) and sem[2] == 0.0


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("rep")
    run_sweep("demo", DemoConfig.from_preset("smoke"), range(3), root / "sweep", progress=False)
    html_path, md_path = build_report([root], root / "report")
    return root, html_path, md_path


def test_report_files(report):
    _root, html_path, md_path = report
    text = html_path.read_text()
    assert "Rastrigin" in text and "95% CI" in text and "n=3" in text
    assert "<td>3</td><td>0</td><td>ok</td>" in text  # the status table: 3 finished
    assert "data:image/png;base64," in text
    md = md_path.read_text()
    for line in md.splitlines():
        if line.startswith("!["):
            target = line[line.rindex("](") + 2 : -1]
            assert (md_path.parent / target).is_file(), target


def test_discover_errors(tmp_path):
    with pytest.raises(EvorobError, match="no such directory"):
        discover([tmp_path / "missing"])
    with pytest.raises(EvorobError, match="no run or sweep"):
        discover([tmp_path])


@pytest.mark.browser
@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="Debian chromium not installed")
def test_report_opens_in_headless_chromium(report):
    playwright = pytest.importorskip("playwright.sync_api")
    _, html_path, _ = report
    n_figures = html_path.read_text().count("<figure>")
    assert n_figures >= 2
    errors: list[str] = []
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            args=[
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
            ],
        )
        page = browser.new_page()
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(html_path.as_uri())
        loaded = page.evaluate(
            "Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)"
        )
        browser.close()
    assert errors == []
    assert len(loaded) == n_figures and all(loaded)
