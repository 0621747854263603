"""The built manual in a real browser: the system's Chromium, headless, driven by Playwright, on
every page of the site at a desktop and a phone width. Each page loads with no console error and
fetches nothing but the site's own files (the site works offline, MathJax included), every image
has loaded, the mathematics is typeset (no TeX source left in the text), every internal link
resolves to a page and an anchor that exist, and the navigation is on screen or one tap away.
Screenshots of the home page and a theory page go to the build folder (``_screenshots/``)."""
from __future__ import annotations

import contextlib
import functools
import http.server
import json
import re
import shutil
import threading
from concurrent.futures import ThreadPoolExecutor
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urljoin, urlsplit

import pytest

from conftest import importer, missing

WIDTHS = (1280, 400)
SCREENSHOTS = ("index", "boundary-layer-bound")  # the home page and a theory page
#: the flags that keep a headless Chromium from reaching out (updates, sync, field trials)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
#: TeX left in the text after MathJax has run: a `$` delimiter or a control word
RAW_TEX = re.compile(r"\$|\\(frac|tilde|hat|bar|sigma|theta|kappa|begin|end|operatorname|mathrm|"
                     r"left|right|sqrt|le|ge|tag)\b")

#: what one page reports, gathered in the page after MathJax has finished (if the page has math)
PAGE_STATE = """async () => {
    if (window.MathJax && MathJax.startup) { await MathJax.startup.promise; }
    const article = document.querySelector("article") || document.body;
    const prose = article.cloneNode(true);
    prose.querySelectorAll("pre, code, script, mjx-container, .highlight").forEach(e => e.remove());
    const math = [...article.querySelectorAll(".math")];
    return {
        images: [...document.images].map(i => ({src: i.currentSrc || i.src,
                                                 ok: i.complete && i.naturalWidth > 0})),
        math: math.length,
        typeset: math.filter(m => m.querySelector("mjx-container")).length,
        tex_errors: [...article.querySelectorAll("mjx-merror")].map(
            e => e.getAttribute("data-mjx-error") || e.textContent),
        text: prose.textContent,
    };
}"""


#: The navigation, in the page: on a desktop the sidebar's page tree and search box are on screen;
#: on a phone they are off screen until the menu button is pressed, and then slide in. The slide
#: is a CSS transition: it is taken to its end state at once (``Animation.finish``), which is
#: what a reader sees once it has played, and a drawer moved by script instead is waited for,
#: bounded by two seconds.
NAVIGATION = """async (desktop) => {
    const tree = document.querySelector(".sidebar-drawer .sidebar-tree");
    const search = document.querySelector(".sidebar-drawer .sidebar-search");
    if (!tree || !search) { return "no sidebar page tree or search box"; }
    const onScreen = (e) => { const r = e.getBoundingClientRect();
        return r.width > 0 && r.height > 0 && r.left >= 0 && r.left < innerWidth
            && r.top < innerHeight && r.bottom > 0 && getComputedStyle(e).visibility !== "hidden"; };
    if (desktop) {
        return onScreen(tree) && onScreen(search) ? "" : "the sidebar is not on screen";
    }
    if (onScreen(tree)) { return "the sidebar covers the page at phone width"; }
    const menu = document.querySelector(".mobile-header .nav-overlay-icon");
    if (!menu || !onScreen(menu)) { return "no menu button on screen"; }
    menu.click();
    document.getAnimations().forEach(a => a.finish());
    const end = performance.now() + 2000;
    while (!(onScreen(tree) && onScreen(search)) && performance.now() < end) {
        await new Promise(requestAnimationFrame);
    }
    const shown = onScreen(tree) && onScreen(search);
    menu.click();
    return shown ? "" : "the menu button does not show the sidebar";
}"""


class _Anchors(HTMLParser):
    """The ids a page offers as link targets and the links it holds (its ``<a href>``: the pages
    are static, no script adds a link)."""

    def __init__(self):
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key == "id" or (tag == "a" and key == "name"):
                self.ids.add(value)
            if tag == "a" and key == "href" and value is not None:
                self.links.append(value)


def parse_page(page: Path) -> _Anchors:
    parser = _Anchors()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser


@pytest.fixture(scope="module")
def site(manual_site):
    out, built = manual_site
    assert built.returncode == 0, built.stderr
    handler = functools.partial(_QuietHandler, directory=str(out))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield out, f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    thread.join()
    server.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def chromium():
    """Playwright's synchronous API and the system's Chromium (never a browser of Playwright's own)."""
    sync_api = importer("playwright.sync_api", "playwright")
    executable = shutil.which("chromium")
    if executable is None:
        missing("the system's Chromium is not installed (tests/install-system-packages.sh installs it)")
    return sync_api, executable


@contextlib.contextmanager
def browser_tab(sync_api, executable: str, profile: Path):
    """A tab of a headless Chromium with a fresh profile (``--user-data-dir``: nothing of an earlier
    run, no cache, no service worker), at the desktop width."""
    with sync_api.sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=executable, headless=True, args=CHROMIUM_ARGS,
            service_workers="block", viewport={"width": WIDTHS[0], "height": 900})
        # a guard against a hang, not a speed check: a page with a thousand equations on a
        # loaded machine takes its time to typeset
        context.set_default_timeout(180_000)
        try:
            yield context.new_page()
        finally:
            context.close()


def test_every_page_in_the_browser(site, chromium, tmp_path):
    out, base = site
    pages = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.html")
                   if not p.relative_to(out).as_posix().startswith(("_static/", "_sources/")))
    assert "index.html" in pages and "boundary-layer-bound.html" in pages
    parsed = {page: parse_page(out / page) for page in pages}
    ids = {page: parsed[page].ids for page in pages}
    # every internal link of every page resolves to a file and an anchor that exist (from the
    # HTML files: the browser adds no link to them)
    problems, link_count, targets = [], 0, set()
    for page in pages:
        for href in parsed[page].links:
            link = urljoin(base + page, href)
            if link.startswith(base):
                link_count += 1
                targets.add(link)
                problems += [f"{page}: {p}" for p in broken(link, base, out, ids)]
    shots = out / "_screenshots"
    shots.mkdir(exist_ok=True)
    # two browsers, each its own Playwright in its own thread (the API is not shared across
    # threads), half of the pages each: the machine's two cores lay out two pages at once
    halves = [pages[0::2], pages[1::2]]
    with ThreadPoolExecutor(max_workers=2) as pool:
        reports = list(pool.map(lambda i: check_pages(chromium, tmp_path / f"profile{i}", base,
                                                      halves[i], shots), range(2)))
    problems += [p for r in reports for p in r["problems"]]
    counts = {"pages": len(pages), "widths": list(WIDTHS)}
    for key in ("images", "equations"):
        counts[key] = sum(r[key] for r in reports)
    counts["links"] = link_count
    counts["distinct link targets"] = len(targets)
    (shots / "counts.json").write_text(json.dumps(counts, indent=1))
    print("manual in the browser:", json.dumps(counts), "screenshots:", shots)
    assert problems == [], "\n".join(problems[:40])
    assert counts["equations"] > 0 and counts["images"] > 0 and counts["links"] > 0
    for name in SCREENSHOTS:
        for width in WIDTHS:
            assert (shots / f"{name}-{width}px.png").stat().st_size > 0


def check_pages(chromium, profile: Path, base: str, pages: list[str], shots: Path) -> dict:
    """Load each page once at the desktop width and check it, then show it at the phone width
    (the same document laid out again, as when a window is narrowed) and check the navigation."""
    sync_api, executable = chromium
    report = {"problems": [], "images": 0, "equations": 0}
    problems = report["problems"]
    with browser_tab(sync_api, executable, profile) as tab:
        events: list[str] = []
        tab.on("console", lambda m: m.type == "error" and events.append(f"console error: {m.text}"))
        tab.on("pageerror", lambda e: events.append(f"script error: {e}"))
        tab.on("requestfailed", lambda r: events.append(f"request failed: {r.url}"))
        tab.on("response", lambda r: r.status >= 400 and events.append(f"HTTP {r.status}: {r.url}"))
        tab.on("request", lambda r: r.url.startswith((base, "data:", "blob:"))
               or events.append(f"request outside the site: {r.url}"))
        for page in pages:
            events.clear()
            tab.set_viewport_size({"width": WIDTHS[0], "height": 900})
            tab.goto(base + page, wait_until="load")
            state = tab.evaluate(PAGE_STATE)
            report["images"] += len(state["images"])
            problems += [f"{page}: image not loaded: {i['src']}" for i in state["images"] if not i["ok"]]
            report["equations"] += state["math"]
            if state["typeset"] != state["math"]:
                problems.append(f"{page}: {state['math']} math elements, {state['typeset']} typeset")
            problems += [f"{page}: TeX error: {e}" for e in state["tex_errors"]]
            raw = RAW_TEX.search(state["text"])
            if raw:
                context_text = state["text"][max(0, raw.start() - 40):raw.end() + 40]
                problems.append(f"{page}: TeX left in the text: ...{context_text!r}...")
            for width in WIDTHS:
                tab.set_viewport_size({"width": width, "height": 900})
                if page.removesuffix(".html") in SCREENSHOTS:
                    tab.screenshot(path=str(shots / f"{page.removesuffix('.html')}-{width}px.png"))
                nav = tab.evaluate(NAVIGATION, width == WIDTHS[0])
                if nav:
                    problems.append(f"{page} at {width} px: navigation: {nav}")
            problems += [f"{page}: {e}" for e in events]
    return report


def broken(link: str, base: str, out: Path, ids: dict[str, set[str]]) -> list[str]:
    """What is wrong with an internal link: a file that is not there, or an anchor not on its page."""
    parts = urlsplit(link)
    path = unquote(parts.path)[len(urlsplit(base).path):] or "index.html"
    if path.endswith("/"):
        path += "index.html"
    if not (out / path).is_file():
        return [f"link to a missing file: {link}"]
    fragment = unquote(parts.fragment)
    if fragment and path in ids and fragment not in ids[path]:
        return [f"link to a missing anchor: {link}"]
    return []


def test_search_finds_a_theory_page(site, chromium, tmp_path):
    """The search box's index answers offline: the page of the counterexample is found."""
    out, base = site
    sync_api, executable = chromium
    with browser_tab(sync_api, executable, tmp_path / "profile") as tab:
        tab.goto(base + "search.html?q=counterexample")
        # the results are listed one by one; the heading says when the search has finished
        sync_api.expect(tab.locator("#search-results h2")).to_have_text("Search Results")
        found = tab.locator("#search-results ul.search li a").evaluate_all(
            "links => links.map(a => a.getAttribute('href'))")
    assert any(link.startswith("boundary-layer-bound.html") for link in found), found
