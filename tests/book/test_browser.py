"""The built book as a reader sees it: every page opened offline in headless Chromium (issue 15.12).

Needs a built book (``make book``), Debian's ``chromium`` and ``chromium-driver`` and selenium, so it
is not part of the fast ``make test``: it runs only with ``BELTVIB_BROWSER=1`` and is skipped
otherwise.  With ``BELTVIB_BROWSER=1`` (as ``.ci/run`` runs it after ``make book``) a missing book,
browser or driver is a failure, never a skip.

Every page of ``_build/html`` is opened from ``file://`` with all name resolution blocked (the book
must read offline) in a window of the size of a laptop screen, and checked for

* math that MathJax did not render, MathJax error nodes, visible ``$``, ``\\(`` or ``\\[`` in text;
* raw markup (``E_e``, ``\\(v_1\\)``, a Markdown table pasted as text) in the page title, the sidebar, link
  texts and the prose;
* a glue placeholder, ``nan`` or a float printed with representation noise (``0.23200000000000004``),
  in the prose and in what notebook cells printed (code cells and code blocks are not read);
* a table wider than the text column (``BELTVIB_BROWSER_WIDE_TABLES=scroll``: only one without a horizontal
  scrollbar a reader can see);
* an issue number of the project's tracker ("issue #9") in the text: a reader has no tracker;
* the line-style key ("solid: stable, dashed: unstable") in a figure caption: each figure carries its own key,
  for the styles it shows (beltvib.io.plotting.line_style_key), so a key in the caption can only repeat or
  contradict it;
* a figure caption that names a line style, marker or area ("dash-dotted", "open circles", "shaded") its figure
  does not draw, as the PNG records it (beltvib.io.plotting.drawn_styles; also without a browser:
  test_built_captions_name_only_what_their_figures_draw);
* an image that failed to load, a resource of the book that failed to load, a request that leaves
  the book (offline reading);
* a figure caption or equation numbered by Sphinx ("Fig. 5", "(1)"), which clashes with the paper's
  own numbers;
* a broken local link (missing file or missing anchor), an executed page (``book/generated/``) without its
  section "Data", a data file linked from a page but missing from the archive ``data/beltvib-data.zip``;
* two pages with the same title, a sidebar entry that differs from its page's title.

All failures of one run are reported together, one line each; a full-page screenshot of every page is
saved under ``_build/screenshots/`` (a CI artifact), with the list of failures in
``_build/screenshots/failures.txt``.
"""
from __future__ import annotations

import base64
import html.parser
import os
import shutil
import sys
import tempfile
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HTML = Path(os.environ.get("BELTVIB_BOOK_HTML", ROOT / "_build" / "html"))  # the built book
SHOTS = ROOT / "_build" / "screenshots"
CHROMIUM = Path(os.environ.get("BELTVIB_CHROMIUM", "/usr/bin/chromium"))
CHROMEDRIVER = Path(os.environ.get("BELTVIB_CHROMEDRIVER", "/usr/bin/chromedriver"))
REQUIRED = os.environ.get("BELTVIB_BROWSER", "") not in ("", "0")
# a laptop screen, CSS pixels (BELTVIB_BROWSER_WINDOW=WxH for another)
WINDOW = tuple(int(v) for v in os.environ.get("BELTVIB_BROWSER_WINDOW", "1366x768").split("x"))
# a table wider than the text column fails ("column"), or only one without a visible scrollbar ("scroll")
WIDE_TABLES = os.environ.get("BELTVIB_BROWSER_WIDE_TABLES", "column")
DATA_SECTION = "data-of-this-page"              # the id of the section "Data" (book/_ext/beltvib_data.py)
DATA_ARCHIVE = "data/beltvib-data.zip"
EXECUTED = "book/generated/"                    # the executed pages
MAX_SHOT_HEIGHT = 30000     # screenshots are cut below this (px)
MATHJAX_TIMEOUT = 120       # s, per page: the checks' script ...
MATH_START = 30             # s, ... of which the document's loading and MathJax's start may take this long each
MAX_LINES_PER_KIND = 12     # failure lines per page and kind; the rest are counted

# pages of a Sphinx build that are not the book's content
NOT_PAGES = {"genindex.html", "search.html", "py-modindex.html"}
NOT_PAGE_DIRS = {"_static", "_sources", "_images", "mathjax", "_downloads"}

browser = pytest.mark.skipif(
    not REQUIRED, reason="browser check of the built book: run with BELTVIB_BROWSER=1 after `make book`")


# ------------------------------------------------------------------------------------------------
# the checks that run inside the page (one script, returns a list of {kind, text})

_PAGE_SCRIPT = r"""
const done = arguments[arguments.length - 1];
const WIDE_TABLES = arguments[0];
const problems = [];
const add = (kind, text) => problems.push({kind: kind, text: String(text).replace(/\s+/g, ' ').trim().slice(0, 160)});
// never read: code a reader does not take as text, math (checked separately), the notebook's code cells;
// code blocks of the prose are skipped too, but not what a notebook cell printed (.cell_output)
const SKIP = 'script, style, noscript, textarea, mjx-container, mjx-assistive-mml, .MathJax, .cell_input, '
           + '[aria-hidden="true"]';
const CODE = 'pre, code, kbd, samp, .highlight';
const hidden = (el) => {
  for (let e = el; e && e.nodeType === 1; e = e.parentElement) {
    const s = getComputedStyle(e);
    if (s.display === 'none' || s.visibility === 'hidden') return true;
  }
  return false;
};
const textNodes = (root) => {
  const out = [];
  if (!root) return out;
  const w = document.createTreeWalker(root, NodeFilter.SHOW_TEXT);
  for (let n = w.nextNode(); n; n = w.nextNode()) {
    const p = n.parentElement;
    if (!p || p.closest(SKIP) || !n.nodeValue.trim()) continue;
    if (p.closest(CODE) && !p.closest('.cell_output')) continue;
    if (hidden(p)) continue;
    out.push(n);
  }
  return out;
};
const context = (n, m) => {
  const s = n.nodeValue; const i = Math.max(0, m.index - 50);
  return s.slice(i, m.index + m[0].length + 50);
};

const finish = () => {
  const main = document.querySelector('main#main-content') || document.querySelector('main') || document.body;
  const article = document.querySelector('article.bd-article') || main;

  // --- math
  const maths = Array.from(document.querySelectorAll('.math, span.math, div.math'));
  if (maths.length && !window.MathJax) add('math', 'MathJax not loaded on a page with ' + maths.length + ' formulas');
  for (const m of maths) {
    if (!m.querySelector('mjx-container') && !m.closest('mjx-container') && !hidden(m))
      add('math', 'not rendered: ' + m.textContent);
  }
  for (const e of document.querySelectorAll('mjx-merror, [data-mjx-error]'))
    add('math', 'MathJax error: ' + (e.getAttribute('data-mjx-error') || e.textContent));

  // --- text of the page: visible TeX, glue placeholders, nan, float noise
  const raw = /\$|\\\(|\\\)|\\\[|\\\]/g;
  const glue = /\{glue(:[a-z]+)?\}|glue:text|<[A-Za-z_.]+ object( at 0x[0-9a-f]+)?>|\bobject at 0x[0-9a-f]+/g;
  const nan = /(^|[^A-Za-z0-9_])(nan|NaN|NAN)(?![A-Za-z0-9_])/g;
  const noise = /\d\.\d*(0{6,}[1-9]|9{6,}\d)\d*/g;
  // the project's tracker ("issue #9", "issues 9 and 17"): a reader of the book has no tracker
  const issue = /\bissues?\s+(#\s?)?\d+|(^|\s)#\d+\b/gi;
  // one line per text node and kind: the first occurrence in context, and how many there are
  const report = (n, re, kind) => {
    const all = Array.from(n.nodeValue.matchAll(re));
    if (all.length) add(kind, (all.length > 1 ? all.length + ' times, first: ' : '') + context(n, all[0]));
  };
  // a subscript or identifier written with "_" in the prose (not in code, not in what a cell printed)
  const sub = /[A-Za-z0-9]_[A-Za-z0-9{\\]/g;
  // a Markdown table pasted as text (inline glue of a table): its rule row, "|---|---|" (or "|—|—|" after smartquotes)
  const mdtable = /\|\s*:?[-\u2013\u2014]+:?\s*\|\s*:?[-\u2013\u2014]+:?\s*\|/g;
  for (const n of textNodes(main)) {
    if (!n.parentElement.closest(CODE)) report(n, sub, 'raw markup');
    if (!n.parentElement.closest(CODE)) report(n, mdtable, 'raw markup');
    report(n, raw, 'raw TeX');
    report(n, glue, 'glue placeholder');
    report(n, nan, 'nan');
    report(n, noise, 'float noise');
    report(n, issue, 'issue number');
  }

  // --- a figure caption with the line-style key (the figure carries its own)
  const key = /\bsolid\W+stable\b|\bdashed\W+unstable\b|dotted arrows/i;
  for (const c of article.querySelectorAll('figcaption, .caption, caption')) {
    const t = c.textContent.replace(/\s+/g, ' ');
    const m = t.match(key);
    if (m) add('caption key', 'the figure carries its own key; caption says "' + m[0] + '": ' + t.slice(0, 100));
  }

  // --- raw markup in the title, the sidebar, link texts (plain-text places)
  const markup = /\$|\\\(|\\\)|\\[A-Za-z]+|[A-Za-z]_[A-Za-z0-9{]|\^\{|[A-Za-z]\^[0-9]/;
  if (markup.test(document.title)) add('raw markup', 'page title: ' + document.title);
  const sidebar = document.querySelector('nav.bd-docs-nav, .bd-sidebar-primary');
  for (const a of (sidebar ? sidebar.querySelectorAll('a') : [])) {
    const t = textNodes(a).map(n => n.nodeValue).join('');
    if (markup.test(t)) add('raw markup', 'sidebar: ' + t);
  }
  for (const a of main.querySelectorAll('a')) {
    const t = textNodes(a).map(n => n.nodeValue).join('');
    if (markup.test(t)) add('raw markup', 'link text: ' + t);
  }

  // --- tables: wider than their container only inside a scroll container whose scrollbar is on screen
  const view = window.innerHeight;
  for (const t of article.querySelectorAll('table')) {
    if (hidden(t)) continue;
    const tw = t.getBoundingClientRect().width;
    let scroller = null;
    for (let e = t.parentElement; e && e !== document.body; e = e.parentElement) {
      const ox = getComputedStyle(e).overflowX;
      if ((ox === 'auto' || ox === 'scroll') && e.scrollWidth > e.clientWidth + 1) { scroller = e; break; }
    }
    const head = (t.querySelector('th') || t.querySelector('td') || t).textContent.replace(/\s+/g, ' ').trim().slice(0, 60);
    if (WIDE_TABLES !== 'scroll' && tw > article.clientWidth + 1) {
      add('wide table', Math.round(tw) + ' px wide in a column of ' + article.clientWidth + ' px: table "' + head + '"');
    } else if (scroller) {
      const h = scroller.getBoundingClientRect().height;
      if (h > view) add('wide table', 'horizontal scrollbar ' + Math.round(h) + ' px below the table top (window '
                        + view + ' px): table "' + head + '"');
    } else if (tw > article.clientWidth + 1) {
      add('wide table', Math.round(tw) + ' px wide in ' + article.clientWidth + ' px, no scrollbar: table "' + head + '"');
    }
  }

  // --- images
  for (const img of document.querySelectorAll('img')) {
    if (!img.complete || img.naturalWidth === 0) add('image', 'failed to load: ' + img.getAttribute('src'));
  }

  // --- numbering by Sphinx, which clashes with the paper's figure and equation numbers
  for (const c of document.querySelectorAll('.caption-number'))
    add('numbering', 'Sphinx caption number "' + c.textContent.trim() + '" in: '
        + (c.closest('figcaption, caption, .caption') || c).textContent);
  for (const e of document.querySelectorAll('.eqno'))
    add('numbering', 'Sphinx equation number ' + e.textContent.trim());

  // --- links and anchors (checked in Python), titles
  const links = Array.from(document.querySelectorAll('a[href]')).map(a => ({href: a.href, text: a.textContent.trim().slice(0, 60)}));
  const ids = Array.from(document.querySelectorAll('[id], a[name]')).map(e => e.id || e.getAttribute('name'));
  const h1 = document.querySelector('main h1, article h1');
  const current = sidebar ? sidebar.querySelector('a.current, li.current > a') : null;
  const cur = current ? textNodes(current).map(n => n.nodeValue).join('').trim() : null;
  done({problems: problems, links: links, ids: ids, title: document.title, sidebar: cur,
        h1: h1 ? h1.textContent.replace(/¶|#/g, '').trim() : null});
};

// wait for the whole document (a large page can still be parsing when the driver hands it over: its later sections,
// and MathJax, a deferred script, are not there yet), then the images and MathJax's typesetting
const poll = (ok, ms) => new Promise(r => {
  const t0 = Date.now();
  const step = () => (ok() || Date.now() - t0 > ms) ? r(ok()) : setTimeout(step, 50);
  step();
});
const MATH_START_MS = arguments[1];
poll(() => document.readyState === 'complete', MATH_START_MS).then((complete) => {
  if (!complete) add('page', 'the document did not finish loading in ' + MATH_START_MS / 1000 + ' s');
  const imgs = Array.from(document.images);
  imgs.forEach(i => { i.loading = 'eager'; });
  const loaded = Promise.all(imgs.map(i => i.complete ? null : new Promise(r => { i.onload = r; i.onerror = r; })));
  // window.MathJax is the configuration object until the deferred script has started MathJax
  const started = () => !!(window.MathJax && MathJax.startup && MathJax.startup.promise);
  const needs = document.querySelector('.math') !== null;
  const math = (needs ? poll(started, MATH_START_MS) : Promise.resolve(started()))
    .then((ok) => ok ? MathJax.startup.promise : (needs && add('math', 'MathJax did not start in '
                                                         + MATH_START_MS / 1000 + ' s'), null));
  // then one more frame, for what the page's own scripts do once MathJax is done
  const settle = () => new Promise(r => setTimeout(r, 250));
  return Promise.all([loaded, math]).then(settle);
}).then(finish, (e) => { add('math', 'MathJax failed: ' + e); finish(); });
"""


@dataclass
class Page:
    rel: str
    problems: list = field(default_factory=list)
    title: str = ""
    sidebar: str | None = None
    h1: str | None = None


class _Ids(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids = set()

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if k == "id" or (tag == "a" and k == "name"):
                self.ids.add(v)


def _ids_of(path: Path, cache: dict) -> set:
    if path not in cache:
        p = _Ids()
        p.feed(path.read_text(encoding="utf-8", errors="replace"))
        cache[path] = p.ids
    return cache[path]


class _FigureParser(html.parser.HTMLParser):
    """The (image source, caption text) of every ``<figure>`` of a page that holds an image."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.figures, self._depth, self._src, self._caption, self._in_caption = [], 0, None, [], 0

    def handle_starttag(self, tag, attrs):
        if tag == "figure":
            self._depth += 1
            if self._depth == 1:
                self._src, self._caption = None, []
        elif self._depth and tag == "img" and self._src is None:
            self._src = dict(attrs).get("src")
        elif self._depth and tag == "figcaption":
            self._in_caption += 1

    def handle_endtag(self, tag):
        if tag == "figcaption" and self._in_caption:
            self._in_caption -= 1
        elif tag == "figure" and self._depth:
            self._depth -= 1
            if not self._depth and self._src:
                self.figures.append((self._src, " ".join("".join(self._caption).split())))

    def handle_data(self, data):
        if self._in_caption:
            self._caption.append(data)


def figure_caption_problems(page: Path) -> tuple[list[str], int]:
    """The figures of ``page`` whose caption names a line style, marker or area the PNG does not draw, as recorded
    in the PNG by beltvib.io.plotting.save_figure (a figure without the record is not checked); returns the
    problems and the number of figures checked."""
    from beltvib.io.plotting import caption_style_problems, read_drawn_styles

    parser = _FigureParser()
    parser.feed(page.read_text(encoding="utf-8", errors="replace"))
    problems, checked = [], 0
    for src, text in parser.figures:
        url = urllib.parse.urlsplit(src)
        if url.scheme or not url.path.lower().endswith(".png"):
            continue
        target = (page.parent / urllib.parse.unquote(url.path)).resolve()
        drawn = read_drawn_styles(target) if target.is_file() else None   # a missing image: the "image" check
        if drawn is None:
            continue
        checked += 1
        problems += [f"{Path(url.path).name}: {p}" for p in caption_style_problems(text, drawn)]
    return problems, checked


def _pages() -> list[Path]:
    pages = []
    for p in sorted(HTML.rglob("*.html")):
        rel = p.relative_to(HTML)
        if rel.parts[0] in NOT_PAGE_DIRS or rel.name in NOT_PAGES:
            continue
        if rel.as_posix() == "index.html" and "http-equiv=\"Refresh\"" in p.read_text(errors="replace"):
            continue  # the redirect to the root page
        pages.append(p)
    return pages


def _driver(profile: Path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", "--hide-scrollbars=false", f"--user-data-dir={profile}",
                 f"--window-size={WINDOW[0]},{WINDOW[1]}", "--force-device-scale-factor=1",
                 # offline: no name resolves, so any request that leaves the book fails (and is reported)
                 "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_page_load_timeout(120)
    driver.set_script_timeout(MATHJAX_TIMEOUT)
    # the window size is that of the viewport in headless mode; make sure of it
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                           {"width": WINDOW[0], "height": WINDOW[1], "deviceScaleFactor": 1, "mobile": False})
    return driver


def _screenshot(driver, target: Path):
    """A full-page screenshot as the reader's window shows the page, top to bottom.

    The viewport is made as tall as the page for the capture, then set back: Chromium's own
    ``captureBeyondViewport`` lays some pages out again at another width and shifts them sideways (the left
    part of the text and the sidebar fell outside the picture, on a page that reads correctly)."""
    metrics = driver.execute_cdp_cmd("Page.getLayoutMetrics", {})
    size = metrics.get("cssContentSize") or metrics["contentSize"]
    height = max(WINDOW[1], min(int(size["height"]), MAX_SHOT_HEIGHT))
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                           {"width": WINDOW[0], "height": height, "deviceScaleFactor": 1, "mobile": False})
    try:
        shot = driver.execute_cdp_cmd("Page.captureScreenshot", {"format": "png"})
    finally:
        driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                               {"width": WINDOW[0], "height": WINDOW[1], "deviceScaleFactor": 1, "mobile": False})
    target.write_bytes(base64.b64decode(shot["data"]))


def _check_page(driver, wide_tables: str = WIDE_TABLES) -> dict:
    """Run the page's checks once the document, its images and MathJax are done (the page opened in ``driver``)."""
    return driver.execute_async_script(_PAGE_SCRIPT, wide_tables, MATH_START * 1000)


def _check_link(page: Path, href: str, ids_here: set, cache: dict) -> str | None:
    """A problem with a local link, or None (external links are not followed: the book reads offline)."""
    url = urllib.parse.urlsplit(href)
    if url.scheme != "file":
        return None
    target = Path(urllib.parse.unquote(url.path))
    if target == page:
        if url.fragment and url.fragment not in ids_here:
            return f"missing anchor #{url.fragment} on this page"
        return None
    try:
        rel = target.relative_to(HTML)
    except ValueError:
        return f"leaves the book: {href}"
    if target.is_dir():
        target = target / "index.html"
    if not target.exists():
        return f"missing file {rel.as_posix()}"
    if url.fragment and target.suffix == ".html" and url.fragment not in _ids_of(target, cache):
        return f"missing anchor {rel.as_posix()}#{url.fragment}"
    return None


def _data_file(href: str) -> str | None:
    """The path under ``data/`` (POSIX) of a link to a data file of the book, or None for any other link."""
    url = urllib.parse.urlsplit(href)
    if url.scheme != "file":
        return None
    try:
        rel = Path(urllib.parse.unquote(url.path)).relative_to(HTML / "data")
    except ValueError:
        return None
    return rel.as_posix()


def _check_archive(data_links: dict) -> None:
    """Every data file a page links is in the archive of all the book's data (a problem of the linking page)."""
    if not data_links:
        return
    import zipfile

    archive = HTML / DATA_ARCHIVE
    if not archive.is_file():
        next(iter(data_links.values())).problems.append(("data", f"missing archive {DATA_ARCHIVE}"))
        return
    with zipfile.ZipFile(archive) as zf:
        names = set(zf.namelist())
    for rel, page in sorted(data_links.items()):
        if rel != archive.name and rel not in names:
            page.problems.append(("data", f"data/{rel} is linked but not in the archive {DATA_ARCHIVE}"))


def _console_problems(driver) -> list[tuple[str, str]]:
    out = []
    try:
        logs = driver.get_log("browser")
    except Exception:  # noqa: BLE001  (a driver without the log endpoint: nothing to read)
        return out
    for entry in logs:
        msg = entry.get("message", "")
        if entry.get("level") != "SEVERE":
            continue
        if "net::ERR_NAME_NOT_RESOLVED" in msg or "ERR_NAME_NOT_RESOLVED" in msg:
            out.append(("offline", "request leaves the book: " + msg.split(" ")[0]))
        elif "Failed to load resource" in msg or "ERR_FILE_NOT_FOUND" in msg:
            out.append(("resource", "failed to load: " + msg.split(" ")[0]))
        # other console messages are not a reader's problem; Jupyter Book 1.0.4 itself logs one on every
        # page (sphinx-thebe's THEBE_JS_URL declared twice), so they are not failures
    return out


def _title_of(page: Page) -> str:
    # Sphinx: "<page title> — <book title>"; the page title is what the sidebar should show
    return page.title.split(" \u2014 ")[0].strip()


def crawl() -> tuple[list[Page], list[str]]:
    """Open every page; return the pages with their problems and the one-line failure list."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    for old in SHOTS.glob("*.png"):
        old.unlink()
    profile = Path(tempfile.mkdtemp(prefix="beltvib-chromium-"))
    cache: dict = {}
    pages = []
    data_links: dict = {}       # data file (relative to data/) -> the first page linking it
    driver = _driver(profile)
    try:
        for path in _pages():
            rel = path.relative_to(HTML).as_posix()
            page = Page(rel)
            pages.append(page)
            _console_problems(driver)  # drop the previous page's messages
            res = None
            for attempt in range(2):  # a second try on a fresh load: a busy machine can stall one script
                driver.get(path.as_uri())
                try:
                    res = _check_page(driver)
                    break
                except Exception as exc:  # noqa: BLE001  (a page whose checks could not run twice is a failure)
                    error = f"checks did not run (twice): {type(exc).__name__}: {exc}".splitlines()[0]
            if res is None:
                page.problems.append(("page", error))
                continue
            page.problems += [(p["kind"], p["text"]) for p in res["problems"]]
            failed_images = {text.removeprefix("failed to load: ") for kind, text in page.problems if kind == "image"}
            page.problems += [(kind, text) for kind, text in _console_problems(driver)
                              if text.removeprefix("request leaves the book: ") not in failed_images]
            page.title, page.sidebar, page.h1 = res["title"], res["sidebar"], res["h1"]
            ids_here = set(res["ids"])
            if rel.startswith(EXECUTED) and DATA_SECTION not in ids_here:
                page.problems.append(("data", "no section \"Data\" linking the run's files (book/_ext/beltvib_data.py)"))
            for link in res["links"]:
                target = _data_file(link["href"])
                if target is not None:
                    data_links.setdefault(target, page)
            seen = set()
            for link in res["links"]:
                problem = _check_link(path, link["href"], ids_here, cache)
                if problem and (problem, link["text"]) not in seen:
                    seen.add((problem, link["text"]))
                    page.problems.append(("link", f"{problem} (link text \"{link['text']}\")"))
            page.problems += [("caption style", p) for p in figure_caption_problems(path)[0]]
            _screenshot(driver, SHOTS / (rel.replace("/", "__").removesuffix(".html") + ".png"))
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
    _check_archive(data_links)

    by_title: dict = {}
    for page in pages:
        by_title.setdefault(_title_of(page), []).append(page.rel)
        if page.sidebar is not None and page.sidebar != _title_of(page):
            page.problems.append(("navigation", f"sidebar entry \"{page.sidebar}\" differs from the page title "
                                                f"\"{_title_of(page)}\""))
    for title, rels in by_title.items():
        if len(rels) > 1:
            for rel in rels:
                next(p for p in pages if p.rel == rel).problems.append(
                    ("navigation", f"page title \"{title}\" shared with {', '.join(r for r in rels if r != rel)}"))

    lines = []
    sidebar_seen = set()  # the sidebar is the same on every page: its problems are listed once
    for page in pages:
        seen, per_kind = set(), {}
        for kind, text in page.problems:
            if (kind, text) in seen or (kind, text) in sidebar_seen:
                continue
            seen.add((kind, text))
            if text.startswith("sidebar: "):
                sidebar_seen.add((kind, text))
            per_kind[kind] = per_kind.get(kind, 0) + 1
            if per_kind[kind] <= MAX_LINES_PER_KIND:
                lines.append(f"{page.rel}: [{kind}] {text}")
        for kind, count in per_kind.items():
            if count > MAX_LINES_PER_KIND:
                lines.append(f"{page.rel}: [{kind}] ... and {count - MAX_LINES_PER_KIND} more of this kind")
    (SHOTS / "failures.txt").write_text("".join(line + "\n" for line in lines), encoding="utf-8")
    return pages, lines


@browser
def test_book_reads_in_a_browser():
    missing = [what for what, ok in (
        (f"the built book ({HTML / 'index.html'}; run `make book`)", (HTML / "index.html").exists()),
        (f"chromium ({CHROMIUM})", CHROMIUM.exists()),
        (f"chromedriver ({CHROMEDRIVER})", CHROMEDRIVER.exists()),
    ) if not ok]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("selenium (pip install -r requirements.txt)")
    assert not missing, "browser check required (BELTVIB_BROWSER=1) but missing: " + "; ".join(missing)

    pages, failures = crawl()
    assert len(pages) >= 2, f"only {len(pages)} pages found under {HTML}"
    assert len(list(SHOTS.glob("*.png"))) == len(pages)
    assert not failures, (f"{len(failures)} problems on {len({f.split(':')[0] for f in failures})} of "
                          f"{len(pages)} pages (screenshots in {SHOTS}):\n" + "\n".join(failures))


# ------------------------------------------------------------------------------------------------
# the check itself can fail: a small page with every defect it looks for must produce every kind

_BAD_PAGE = """<!DOCTYPE html><html><head><title>E_e = 400 \\(v_1\\) \u2014 book</title></head><body>
<nav class="bd-docs-nav"><a class="current" href="#">E_e = 400 \\(v_1\\)</a></nav>
<main id="main-content"><article class="bd-article" style="width:400px">
<h1>A page</h1>
<p>The amplitude $\\alpha$ is 0.23200000000000004 and nan; see {glue:text}.</p>
<p>| M | peak | |—|—| | 0 | 0.0155 |</p>
<span class="math notranslate nohighlight">\\(x^2\\)</span>
<table><tr><th style="white-space:nowrap">""" + "wide " * 200 + """</th></tr></table>
<img src="missing.png">
<figure><figcaption><span class="caption-number">Fig. 5 </span>Figure 4 reproduced</figcaption></figure>
<figure><figcaption>Relative detuning. Solid: stable, dashed: unstable.</figcaption></figure>
<p>The goal of issue #9 is not met.</p>
<a href="nowhere.html">a v_1 link</a> <a href="#no-such-anchor">here</a>
</article></main></body></html>"""


@browser
def test_check_finds_every_defect(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text(_BAD_PAGE, encoding="utf-8")
    profile = tmp_path / "profile"
    driver = _driver(profile)
    try:
        driver.get(page.as_uri())
        res = _check_page(driver)
        links = [_check_link(page, link["href"], set(res["ids"]), {}) for link in res["links"]]
    finally:
        driver.quit()
    kinds = {p["kind"] for p in res["problems"]}
    assert kinds >= {"math", "raw TeX", "glue placeholder", "nan", "float noise", "raw markup", "wide table",
                     "image", "numbering", "issue number", "caption key"}, res["problems"]
    texts = " | ".join(p["text"] for p in res["problems"])
    assert "page title" in texts and "sidebar" in texts and "link text" in texts
    assert "|—|—|" in texts          # a Markdown table pasted as text
    assert sum(1 for p in links if p) == 2, links


# a page as it should be: nothing to report (the checks do not cry wolf)
_GOOD_PAGE = """<!DOCTYPE html><html><head><title>Figure 4: damping at E\u2091 = 400 \u2014 book</title></head><body>
<nav class="bd-docs-nav"><a class="current" href="#">Figure 4: damping at E\u2091 = 400</a></nav>
<main id="main-content"><article class="bd-article" style="width:400px">
<h1 id="top">Figure 4</h1>
<p>The amplitude is 0.0232 at a speed of 0.2320; the reduction is 41.2 %. See <a href="#top">the top</a>.</p>
<div class="highlight"><pre>make book  # $HOME, float("nan"), v_1, \\(x\\)</pre></div>
<div class="cell_input"><pre>glue("x_1", float("nan"))</pre></div>
<div style="overflow-x:auto; max-height: 200px"><table><tr><th style="white-space:nowrap">""" + "wide " * 200 + """</th></tr>
</table></div>
<img src="data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNkYPhfDwAChwGA60e6kgAAAABJRU5ErkJggg==">
<figure><figcaption>Figure 4 reproduced (the paper's number): the stable and unstable steady states</figcaption></figure>
<p>The issues of a moving belt, mode 3 (#3 is not an issue number when it is code: <code>issue #9</code>).</p>
</article></main></body></html>"""


@browser
def test_check_passes_a_good_page(tmp_path):
    page = tmp_path / "good.html"
    page.write_text(_GOOD_PAGE, encoding="utf-8")
    driver = _driver(tmp_path / "profile")
    try:
        driver.get(page.as_uri())
        res = _check_page(driver, "scroll")
        links = [_check_link(page, link["href"], set(res["ids"]), {}) for link in res["links"]]
    finally:
        driver.quit()
    assert res["problems"] == [] and not any(links), (res["problems"], links)
    assert res["sidebar"] == res["title"].split(" \u2014 ")[0]


@browser
def test_a_table_wider_than_the_column_fails_even_with_a_scrollbar(tmp_path):
    """By default (``BELTVIB_BROWSER_WIDE_TABLES=column``) the good page's wide table, which scrolls in its own box,
    is a fault: a table must fit its column (the full table belongs in the page's CSV)."""
    page = tmp_path / "good.html"
    page.write_text(_GOOD_PAGE, encoding="utf-8")
    driver = _driver(tmp_path / "profile")
    try:
        driver.get(page.as_uri())
        res = _check_page(driver, "column")
    finally:
        driver.quit()
    assert [p["kind"] for p in res["problems"]] == ["wide table"], res["problems"]
    assert "in a column of 400 px" in res["problems"][0]["text"]


def _mathjax_js() -> Path:
    """The MathJax the book serves (django-static-mathjax's es5 build; ``make mathjax`` copies it into the book)."""
    import mathjax

    return Path(mathjax.__file__).parent / "static" / "mathjax" / "es5" / "tex-chtml.js"


@browser
def test_math_is_checked_only_once_mathjax_has_started(tmp_path):
    """A page whose MathJax starts late (on CI a large page was handed over still loading, MathJax not yet run):
    the checks wait for it and find the formula rendered, where they used to report it unrendered."""
    js = _mathjax_js()
    # MathJax's configuration is there from the start, the script itself comes 1.5 s after the load event
    page = tmp_path / "late.html"
    page.write_text(_mini_page("Late", "Late", '<p><span class="math notranslate nohighlight">\\(x^2\\)</span></p>')
                    .replace("</head>", "<script>window.MathJax = {options: {processHtmlClass: 'math'}};"
                             "window.addEventListener('load', () => setTimeout(() => {"
                             "const s = document.createElement('script'); s.src = " + repr(js.as_uri()) + ";"
                             "document.head.appendChild(s);}, 1500));</script></head>"), encoding="utf-8")
    driver = _driver(tmp_path / "profile")
    try:
        driver.get(page.as_uri())
        res = _check_page(driver, "scroll")
        rendered = driver.execute_script("return document.querySelectorAll('.math mjx-container').length")
    finally:
        driver.quit()
    assert res["problems"] == [] and rendered == 1, res["problems"]


def _mini_page(title, sidebar, body):
    return (f"<!DOCTYPE html><html><head><title>{title} \u2014 book</title></head><body>"
            f"<nav class='bd-docs-nav'><a class='current' href='#'>{sidebar}</a></nav>"
            f"<main id='main-content'><article class='bd-article'><h1 id='top'>{title}</h1>{body}"
            f"</article></main></body></html>")


@browser
def test_crawl_reports_navigation_links_and_tall_wide_tables(tmp_path, monkeypatch):
    book = tmp_path / "html"
    (book / "book").mkdir(parents=True)
    tall = ("<div style='overflow-x:auto'><table><tr><th style='white-space:nowrap'>" + "wide " * 300
            + "</th></tr>" + "<tr><td>row</td></tr>" * 80 + "</table></div>")
    (book / "book" / "a.html").write_text(_mini_page("Figures 4-6", "Figure 4", tall
                                                     + "<a href='b.html#nowhere'>b</a> <a href='c.html'>c</a>"))
    (book / "book" / "b.html").write_text(_mini_page("Figures 4-6", "Figures 4-6", "<a href='a.html#top'>a</a>"))
    monkeypatch.setattr(sys.modules[__name__], "HTML", book)
    monkeypatch.setattr(sys.modules[__name__], "SHOTS", tmp_path / "shots")
    pages, lines = crawl()
    assert [p.rel for p in pages] == ["book/a.html", "book/b.html"]
    text = "\n".join(lines)
    assert 'book/a.html: [navigation] sidebar entry "Figure 4" differs' in text, text
    assert "book/a.html: [navigation] page title \"Figures 4-6\" shared with book/b.html" in text, text
    assert "book/a.html: [link] missing anchor book/b.html#nowhere" in text, text
    assert "book/a.html: [link] missing file book/c.html" in text, text
    assert "book/a.html: [wide table]" in text, text
    assert not any(line.startswith("book/b.html: [link]") for line in lines), text
    assert len(list((tmp_path / "shots").glob("*.png"))) == 2
    # full-page screenshots at the window's width: the tall page (80 table rows) is taller than the window
    from PIL import Image
    with Image.open(tmp_path / "shots" / "book__a.png") as shot:
        assert shot.size[0] == WINDOW[0] and shot.size[1] > WINDOW[1], shot.size


@browser
def test_crawl_checks_the_data_of_executed_pages(tmp_path, monkeypatch):
    import zipfile

    book = tmp_path / "html"
    gen = book / "book" / "generated"
    gen.mkdir(parents=True)
    (book / "data" / "run_a").mkdir(parents=True)
    (book / "data" / "run_a" / "x.csv").write_text("gamma\n0.1\n")
    (book / "data" / "run_a" / "y.csv").write_text("gamma\n0.2\n")
    data = ("<section id='data-of-this-page'><h2>Data</h2><a href='../../data/run_a/x.csv'>x</a> "
            "<a href='../../data/run_a/y.csv'>y</a> <a href='../../data/beltvib-data.zip'>all</a></section>")
    (gen / "run_a.html").write_text(_mini_page("Run A", "Run A", data))
    (gen / "run_b.html").write_text(_mini_page("Run B", "Run B", "<p>no data section</p>"))
    monkeypatch.setattr(sys.modules[__name__], "HTML", book)
    monkeypatch.setattr(sys.modules[__name__], "SHOTS", tmp_path / "shots")
    _, lines = crawl()
    text = "\n".join(lines)
    assert 'book/generated/run_b.html: [data] no section "Data"' in text, text
    assert "book/generated/run_a.html: [data] missing archive data/beltvib-data.zip" in text, text
    assert "[link] missing file data/beltvib-data.zip" in text, text
    with zipfile.ZipFile(book / "data" / "beltvib-data.zip", "w") as zf:
        zf.writestr("run_a/x.csv", "gamma\n0.1\n")
    _, lines = crawl()
    text = "\n".join(lines)
    assert "book/generated/run_a.html: [data] data/run_a/y.csv is linked but not in the archive" in text, text
    assert "run_a/x.csv is linked" not in text and "[link]" not in text, text


# ------------------------------------------------------------------------------------------------
# without a browser: the reproduce page names every template and every run of the book


def test_reproduce_page_lists_every_template_and_run():
    import yaml

    text = (ROOT / "book" / "reproduce.md").read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.startswith("| `notebooks/")]
    templates = sorted(p.relative_to(ROOT).as_posix() for p in _templates())
    listed = sorted(row.split("`")[1] for row in rows)
    assert listed == templates, f"book/reproduce.md lists {listed}, notebooks/ holds {templates}"
    runs = yaml.safe_load((ROOT / "runs.yml").read_text())["runs"]
    for run in runs:
        row = next(r for r in rows if r.split("`")[1] == run["template"])
        assert f"`{run['name']}`" in row, f"run {run['name']} missing from the row of {run['template']}"


# the sources of the book's prose: no issue numbers of the project's tracker, no references a reader of the book
# cannot follow ("see the README"); the browser check reads the rendered pages, this one the sources, in `make test`
ISSUE_NUMBER = r"\bissues?\s+(#\s?)?\d+|(^|\s)#\d+\b"
OUTSIDE_THE_BOOK = r"\b(see|in) the README\b|\bREADME\.md\b"
# notebooks edited on another branch at the time of this check (remove once merged)
PROSE_PENDING = set()


def _templates():
    from bookrun.templates import TEMPLATE_SUFFIXES

    return sorted(p for s in TEMPLATE_SUFFIXES for p in (ROOT / "notebooks").glob(f"*{s}"))


def _prose_sources():
    import re

    from bookrun.templates import read_template

    for path in sorted((ROOT / "book").glob("*.md")):
        text = path.read_text(encoding="utf-8")
        yield path.relative_to(ROOT).as_posix(), re.sub(r"```.*?```", "", text, flags=re.S)
    for path in _templates():
        rel = path.relative_to(ROOT).as_posix()
        if rel in PROSE_PENDING:
            continue
        yield rel, "\n".join(c.source for c in read_template(path).cells if c.cell_type == "markdown")


def test_the_book_prose_names_no_issue_number_and_nothing_outside_the_book():
    import re

    found = [f"{rel}: {m.group(0).strip()!r}" for rel, text in _prose_sources()
             for pattern in (ISSUE_NUMBER, OUTSIDE_THE_BOOK) for m in re.finditer(pattern, text, re.I)]
    assert found == [], "\n".join(found)
    assert re.search(ISSUE_NUMBER, "the goal of issue #9", re.I) and re.search(OUTSIDE_THE_BOOK, "see the README")


# ------------------------------------------------------------------------------------------------
# captions against what their figures draw (no browser needed: the PNG records it)

def _page_with_figure(directory: Path, caption_html: str) -> Path:
    """A page of one figure (a solid line with circles, saved by save_figure) and ``caption_html``."""
    import numpy as np

    from beltvib.io.plotting import new_figure, save_figure

    (directory / "_images").mkdir(parents=True, exist_ok=True)
    fig, ax = new_figure()
    ax.plot(np.linspace(0, 1, 5), np.linspace(0, 1, 5), "o-", label="computed")
    save_figure(fig, directory / "_images" / "f.png")
    page = directory / "page.html"
    page.write_text(f"""<html><body><figure class="align-default"><div class="cell_output"><img alt="" src="_images/f.png"
/></div><figcaption><p><span class="caption-text">{caption_html}</span></p></figcaption></figure>
<figure><img src="elsewhere.svg"/><figcaption>dash-dotted: not a PNG of the book, not read</figcaption></figure>
</body></html>""", encoding="utf-8")
    return page


def test_a_caption_naming_what_its_figure_does_not_draw_is_found(tmp_path):
    """Issue 22.9: the check fails on a wrong caption and passes the right one."""
    page = _page_with_figure(tmp_path, "Computed (solid, <em>circles</em>); dash-dotted: the paper's value")
    problems, checked = figure_caption_problems(page)
    assert checked == 1 and len(problems) == 1 and "'dash-dotted'" in problems[0] and "f.png" in problems[0]
    page = _page_with_figure(tmp_path / "ok", "Computed (solid line, open circles)")
    assert figure_caption_problems(page) == ([], 1)


def test_built_captions_name_only_what_their_figures_draw():
    """Every figure of the built book whose PNG records what it draws: its caption names nothing else."""
    if not (HTML / "index.html").exists():
        if REQUIRED:
            pytest.fail(f"the built book is missing ({HTML / 'index.html'}; run `make book`)")
        pytest.skip("no built book (make book)")
    lines, total = [], 0
    for page in _pages():
        problems, checked = figure_caption_problems(page)
        total += checked
        lines += [f"{page.relative_to(HTML).as_posix()}: {p}" for p in problems]
    assert not lines, "\n".join(lines)
    if REQUIRED:
        assert total > 0, "no figure of the built book records what it draws (built before beltvib recorded it?)"
