"""The built documentation site (``python -m sphinx -W --keep-going -b html docs docs/_build/html``, which the
README's test command runs before pytest) in a real headless Chromium, served over HTTP from this machine as a
hosting service would serve it:

* the front page and one tutorial page show their figures: every image of the page's content is loaded
  (``naturalWidth > 0``) and drawn at its place (the screenshot's pixels in the image's box are not one colour);
* the search page, Sphinx's own client-side search running in the browser, lists a result whose text says
  "computed torque".

Without a built site the tests skip locally (build it first) and fail on CI. With ``DELTA_PIN_DOCS_SHOTS`` naming a
directory, the screenshots are saved there (``index.png``, ``tutorial.png``, ``search.png``).
"""

from __future__ import annotations

import functools
import http.server
import io
import json
import os
import re
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from helpers import REPO_ROOT, DevToolsChromium

pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("browser"), pytest.mark.slow]

SITE = REPO_ROOT / "docs" / "_build" / "html"
VIEWPORT = (1280, 900)
TIMEOUT_S = 30.0
BLANK_SHARE = 0.01
"""An image is drawn when at least this share of its box's pixels differs from the box's commonest colour: a blank
(or missing) image leaves its box one colour, and any figure the site shows has lines, text or shading over more
than 1 % of its area."""
SUMMARIES_S = 5.0  # after the search has finished, the time its results' summaries (fetched pages) have to arrive
COLOUR_STEP = 0.05  # a pixel differs from the commonest colour by more than this in some channel (0–1 scale)


def site() -> Path:
    if not (SITE / "index.html").is_file():
        message = f"no built site at {SITE.relative_to(REPO_ROOT)}: run python -m sphinx -W --keep-going -b html " \
                  "docs docs/_build/html first"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return SITE


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # the server's signature; no log on stderr
        pass


@pytest.fixture(scope="module")
def served() -> Iterator[str]:
    """The built site served on the loopback address (the search fetches pages, which file:// forbids)."""
    handler = functools.partial(_Quiet, directory=str(site()))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def browser(served) -> Iterator[DevToolsChromium]:
    """Headless Chromium over DevTools, one page of the viewport's size, the loopback reachable (the served site)."""
    with DevToolsChromium(VIEWPORT, timeout=TIMEOUT_S, loopback=True) as driven:
        yield driven


def page_shot(browser: DevToolsChromium) -> tuple[np.ndarray, bytes]:
    """The whole page (not only the viewport) as RGB pixels (H, W, 3) in [0, 1], and as PNG bytes."""
    import matplotlib.image

    png = browser.png(full_page=True)
    return matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3], png


# every image of the page's content, once it has loaded (or failed to), with its box on the page [CSS px]
IMAGES = """(async () => {
  const images = [...document.querySelectorAll('article[role="main"] img')];
  await Promise.all(images.map((i) => i.complete ? null : new Promise((r) => { i.onload = i.onerror = r; })));
  return images.map((i) => {
    const box = i.getBoundingClientRect();
    return {src: i.getAttribute('src'), natural: i.naturalWidth,
            x: box.left + window.scrollX, y: box.top + window.scrollY, w: box.width, h: box.height};
  });
})()"""


def drawn_share(pixels: np.ndarray, box: dict) -> float:
    """The share of the pixels in ``box`` that differ from the box's commonest colour."""
    x0, y0 = int(np.ceil(box["x"])), int(np.ceil(box["y"]))
    x1, y1 = int(box["x"] + box["w"]), int(box["y"] + box["h"])
    patch = pixels[y0:y1, x0:x1].reshape(-1, 3)
    if patch.size == 0:
        return 0.0
    colours, counts = np.unique(np.round(patch, 2), axis=0, return_counts=True)
    common = colours[np.argmax(counts)]
    return float(np.mean(np.abs(patch - common).max(axis=1) > COLOUR_STEP))


def save(png: bytes, name: str) -> None:
    if folder := os.environ.get("DELTA_PIN_DOCS_SHOTS"):
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / name).write_bytes(png)


def figures_drawn(browser: DevToolsChromium, url: str, shot: str) -> list[dict]:
    """Open ``url``; every content image loaded and drawn (see the module doc). Returns the images."""
    browser.open(url)
    images = browser.evaluate(IMAGES)
    assert images, f"{url}: no image in the page's content"
    browser.evaluate("window.scrollTo(0, 0)")
    pixels, png = page_shot(browser)
    save(png, shot)
    for image in images:
        assert image["natural"] > 0, f"{url}: {image['src']} did not load"
        assert image["w"] > 0 and image["h"] > 0, f"{url}: {image['src']} has no box on the page"
        assert image["y"] + image["h"] <= pixels.shape[0], f"{url}: {image['src']} is below the screenshot"
        share = drawn_share(pixels, image)
        assert share >= BLANK_SHARE, f"{url}: {image['src']} is blank where it stands ({share:.4f} drawn)"
    return images


def tutorial_pages() -> list[Path]:
    """The gallery's pages that show a figure of their example."""
    pages = sorted((site() / "tutorials").glob("plot_*.html"))
    return [p for p in pages if re.search(r'<img[^>]+class\s*=\s*"sphx-glr-(?:single|multi)-img', p.read_text("utf-8"))]


def test_the_front_page_shows_its_figure(browser, served):
    images = figures_drawn(browser, f"{served}/index.html", "index.png")
    assert any(i["src"].endswith("delta.png") for i in images)


def test_a_tutorial_page_shows_its_figures(browser, served):
    pages = tutorial_pages()
    assert pages, "no tutorial page of the site shows a figure of its example"
    images = figures_drawn(browser, f"{served}/tutorials/{pages[0].name}", "tutorial.png")
    assert any("sphx_glr_" in i["src"] for i in images)


# the search results once Sphinx's search has finished: each result's text (title and summary) and link
RESULTS = """(() => {
  const status = document.querySelector('#search-results .search-summary');
  const items = [...document.querySelectorAll('#search-results ul.search li')];
  // the summary line is empty until the search has finished (with results or without)
  return {done: !!status && status.innerText.trim().length > 0, status: status ? status.innerText : '',
          items: items.map((li) => ({text: li.innerText, href: li.querySelector('a').href}))};
})()"""

# the text of a result's page, as the browser fetches it from the site
PAGE_TEXT = """(async () => {
  const html = await (await fetch(%s)).text();
  const main = new DOMParser().parseFromString(html, 'text/html').querySelector('article[role="main"]');
  return main ? main.innerText : '';
})()"""

PHRASE = "computed torque"


def says(text: str) -> bool:
    return PHRASE in " ".join(text.lower().split())


def test_the_search_finds_computed_torque(browser, served):
    """A result says "computed torque": in the summary the search shows, or (the summary is cut around the first
    term it finds, which may be "torque" alone) on the page the result links to."""
    browser.open(f"{served}/search.html?q=computed+torque")
    deadline = time.monotonic() + TIMEOUT_S
    results = browser.evaluate(RESULTS)
    while not results["done"] and time.monotonic() < deadline:  # the search runs, then lists its results
        time.sleep(0.2)
        results = browser.evaluate(RESULTS)
    assert results["done"], "the search did not finish"
    deadline = time.monotonic() + SUMMARIES_S
    while not any(says(item["text"]) for item in results["items"]) and time.monotonic() < deadline:
        time.sleep(0.2)  # the summaries arrive as their pages are fetched
        results = browser.evaluate(RESULTS)
    _, png = page_shot(browser)
    save(png, "search.png")
    assert results["items"], f"the search found nothing: {results['status']}"
    hits = [item["href"] for item in results["items"]
            if says(item["text"]) or says(browser.evaluate(PAGE_TEXT % json.dumps(item["href"])))]
    assert hits, f"no result says {PHRASE!r}: {[item['text'][:80] for item in results['items'][:5]]}"
