"""The browser check's page-fit rules (``FIT_JS`` of ``scripts/check_book_in_browser.py``) on
pages built to break them: each block below is too wide by construction, or fits by
construction, and the check must say exactly which. Needs Chromium (``make browser`` installs
it); skipped without it."""

from __future__ import annotations

import base64
import importlib.util
import io
import shutil
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
pytestmark = pytest.mark.skipif(shutil.which(CHROMIUM) is None, reason="needs chromium")

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "check_book_in_browser.py"


def _check_module():
    spec = importlib.util.spec_from_file_location("check_book_in_browser", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _png(width: int) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (width, 20), "white").save(buf, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


STYLE = """<style>
body { margin: 0; font: 14px monospace; }
article { width: 688px; max-width: calc(100vw - 32px); margin: 0 16px; }
pre { overflow-x: auto; margin: 0; }
img { max-width: 100%; }
</style>"""


def _cell(inner: str) -> str:
    return f'<div class="cell"><div class="cell_output">{inner}</div></div>'


def _page(*cells: str) -> str:
    return f"<html><head>{STYLE}</head><body><article>{''.join(cells)}</article></body></html>"


@pytest.fixture(scope="module")
def fit():
    from playwright.sync_api import sync_playwright

    check = _check_module()
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=check.CHROMIUM_ARGS)
        page = browser.new_page()

        def run(html: str, width: int) -> list[str]:
            page.set_viewport_size({"width": width, "height": 600})
            page.set_content(html)
            return page.evaluate(check.FIT_JS, [width == check.WIDE, check.MAX_IMAGE_SCALE,
                                                check.MIN_FIGURE_FRACTION])

        yield run
        browser.close()


def test_at_1280_px_every_block_wider_than_its_box_is_named(fit):
    table = ('<div class="output text_html"><div style="overflow-x: auto"><table><tr>'
             f'<td style="white-space: nowrap">{"w" * 150}</td></tr></table></div></div>')
    html = _page(
        _cell(f"<pre>{'x' * 100}</pre>"),   # 100 characters of 8.4 px: 840 px in 688
        _cell(f"<pre>{'y' * 60}</pre>"),    # 504 px: fits
        _cell(f'<img src="{_png(1000)}">'),  # shown at 688 px, drawn 1.45 times wider
        _cell(f'<img src="{_png(700)}">'),   # 700 / 688 = 1.02: within the allowed 1.1
        _cell(table),                        # 150 characters of a table cell: 1260 px
        _cell(f'<img src="{_png(372)}">'),   # 372 / 688 = 0.54 of the column
        _cell(f'<img src="{_png(580)}">'),   # 0.84 of the column: a cropped full-width figure
    )
    problems = fit(html, 1280)
    assert len(problems) == 4, problems
    assert problems[0].startswith("cell 1 output: a line is wider than its box")
    assert '"xxxx' in problems[0] and "(100 characters)" in problems[0]
    assert problems[1].startswith("cell 5 output: an HTML output (table) is")
    assert problems[2].startswith("cell 3 output: a figure is drawn 1000 px wide and shown at")
    assert problems[3] == ("cell 6 output: a figure is shown at 372 px in a 688 px column "
                           "(less than 0.8 of it)")


def test_at_375_px_a_wide_block_may_scroll_only_inside_its_own_box(fit):
    scrolling = _page(_cell(f"<pre>{'x' * 100}</pre>"),
                      _cell('<div class="output text_html"><div style="overflow-x: auto">'
                            f'<table><tr><td style="white-space: nowrap">{"w" * 150}</td>'
                            "</tr></table></div></div>"))
    assert fit(scrolling, 375) == []
    spilling = _page(_cell('<div class="output text_html"><table><tr>'
                           f'<td style="white-space: nowrap">{"w" * 150}</td></tr></table>'
                           "</div>"))
    problems = fit(spilling, 375)
    assert problems[0].startswith("the page scrolls sideways")
    assert "its box does not scroll" in problems[1]
