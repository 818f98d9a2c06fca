"""The docs site's equations render offline: the built method page, opened in headless
Chromium with no network, shows KaTeX's output for every arithmatex span and no raw TeX."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest
from browser import chromium, needs_chromium

pytestmark = pytest.mark.xdist_group("docs")  # one build of the site (conftest.docs_build)


class _MathSpans(HTMLParser):
    """Per ``arithmatex`` element: whether KaTeX rendered it, and its text outside KaTeX's
    TeX annotation (which keeps the source for copying)."""

    def __init__(self) -> None:
        super().__init__()
        self.spans: list[dict] = []
        self._stack: list[tuple[str, bool, bool]] = []  # tag, opens a span, opens annotation

    def handle_starttag(self, tag, attrs):
        classes = (dict(attrs).get("class") or "").split()
        opens = "arithmatex" in classes
        if opens:
            self.spans.append({"katex": False, "error": False, "text": ""})
        if self.spans and self._inside():
            self.spans[-1]["katex"] |= "katex" in classes
            self.spans[-1]["error"] |= "katex-error" in classes
        self._stack.append((tag, opens, tag == "annotation"))

    def handle_endtag(self, tag):
        while self._stack and self._stack.pop()[0] != tag:
            pass  # unclosed elements (HTML allows some) end with their parent

    def handle_data(self, data):
        if self._inside() and not any(annotation for _, _, annotation in self._stack):
            self.spans[-1]["text"] += data

    def _inside(self) -> bool:
        return any(opens for _, opens, _ in self._stack)


@pytest.fixture(scope="module")
def site(docs_build) -> Path:
    """The docs site, built from this checkout with ``mkdocs build --strict``."""
    out, done = docs_build
    assert done.returncode == 0, done.stderr
    return out


def test_method_page_loads_math_from_the_site_only(site):
    html = (site / "method" / "index.html").read_text(encoding="utf-8")
    sources = re.findall(r'<script[^>]*\ssrc="([^"]+)"', html)
    sheets = re.findall(r'<link[^>]*rel="stylesheet"[^>]*href="([^"]+)"', html)
    assert any("katex" in s for s in sources) and any("katex" in s for s in sheets)
    for url in sources + sheets:
        assert "//" not in url, f"the method page loads {url} from the network"
        assert (site / "method" / url).resolve().is_file(), url
    assert html.count('class="arithmatex"') > 20  # the page has its equations


@needs_chromium
def test_method_page_shows_rendered_math_offline(site, tmp_path):
    page = (site / "method" / "index.html").as_uri()
    dom = chromium(
        page, tmp_path / "profile", "--virtual-time-budget=10000", "--dump-dom", window=(1100, 900)
    ).stdout
    parser = _MathSpans()
    parser.feed(dom)
    spans = parser.spans
    assert len(spans) > 20, "no arithmatex elements in the rendered page"
    unrendered = [s["text"][:60] for s in spans if not s["katex"] or s["error"]]
    assert not unrendered, f"{len(unrendered)} of {len(spans)} not rendered: {unrendered[:3]}"
    raw = [s["text"][:60] for s in spans if re.search(r"\\[(\[]|\\[a-zA-Z]", s["text"])]
    assert not raw, f"raw TeX left on the page: {raw[:3]}"
