"""The documentation site builds with `mkdocs build` as the README gives it, with no warning (every
page, the generated reference); every page opens clean in Chromium from the file system (no console
error, no request off the folder, no internal link that leads nowhere) and fits a 1280 px window; the
reference gives every field its type, default, unit and allowed values; the search box finds a word
from the file system and from a web server; every pointer to the documentation resolves."""

import csv
import os
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
RECORDED = ROOT / "tests" / "reports" / "data" / "reproduction_recorded.csv"


def hooks():
    """The site's hook module, docs/_hooks/generate.py (the generated pages)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_hooks_generate", ROOT / "docs" / "_hooks" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def build(config: Path, out: Path) -> tuple[int, list[str], str]:
    """Run ``mkdocs build -f config -d out``: (exit code, the log's warning and error lines, the log).
    Without ``-q``, which would drop the warnings before strict mode counts them: a warning is seen
    here whether the configuration is strict or not."""
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "-f", str(config), "-d", str(out)], cwd=ROOT,
                          capture_output=True, text=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
                          timeout=600)
    log = done.stdout + done.stderr
    return done.returncode, [line for line in log.splitlines() if line.startswith(("WARNING", "ERROR"))], log


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    code, problems, log = build(ROOT / "mkdocs.yml", out)
    assert code == 0 and not problems, problems or log[-2000:]
    return out


def test_a_warning_fails_the_build_check_and_the_generated_tables_give_none(tmp_path):
    """The check the site fixture makes, on a small site with the same theme, plugins, Markdown and
    link validation (no hooks, not strict): a page with a planted reference link to nowhere and a
    link to a missing section is reported, and the same text in a table made as the hook makes the
    reference's tables is not."""
    generate = hooks()
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    for key in ("hooks", "nav", "exclude_docs"):
        config.pop(key)
    docs = tmp_path / "docs"
    docs.mkdir()
    config.update(docs_dir=str(docs), strict=False)
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(config), encoding="utf-8")
    text = "plumb lines, each [[x1, y1], [x2, y2]] [unit]"
    (docs / "index.md").write_text("# Escaped\n\n" + generate._table(["`lines`", "meaning"], [["`lines`", text]]),
                                   encoding="utf-8")
    (docs / "planted.md").write_text(f"# Planted\n\n{text}\n\n[A section](index.md#nowhere)\n", encoding="utf-8")
    code, problems, log = build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert code == 0, log[-2000:]
    assert len(problems) == 2 and all("planted.md" in p for p in problems), problems
    assert any("'unit'" in p for p in problems) and any("#nowhere" in p for p in problems), problems
    config["strict"] = True
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(config), encoding="utf-8")
    assert build(tmp_path / "mkdocs.yml", tmp_path / "site")[0] == 1


def test_the_generated_reference_covers_every_command_and_the_study_spec(site):
    from wheeliekit.cli import app
    import typer

    cli = (site / "reference" / "cli.html").read_text(encoding="utf-8")
    root = typer.main.get_command(app)
    for name in root.commands:
        assert f"wheeliekit {name}" in cli, name
    spec = (site / "reference" / "study-spec.html").read_text(encoding="utf-8")
    assert "StudySpec" in spec and "sampling" in spec
    assert "FITTING_COLUMNS" in (site / "reference" / "columns.html").read_text(encoding="utf-8")
    assert "solve_liftoff" in (site / "reference" / "api.html").read_text(encoding="utf-8")
    assert "964.3" in (site / "reproduction.html").read_text(encoding="utf-8")


def html_tables(page_html: str) -> dict[str, list[list[str]]]:
    """The tables of a built page, each under the heading before it: {heading: rows of cell texts}
    (header row first), as a reader sees the cells (tags dropped, entities decoded)."""
    from html.parser import HTMLParser

    class Tables(HTMLParser):
        def __init__(self):
            super().__init__()
            self.found, self.heading, self.text, self.row, self.rows, self.depth = {}, "", None, None, None, 0

        def handle_starttag(self, tag, attrs):
            if tag in ("h1", "h2", "h3", "td", "th"):
                self.text = []
            elif tag == "table":
                self.rows = []
            elif tag == "tr":
                self.row = []

        def handle_endtag(self, tag):
            if tag in ("h1", "h2", "h3") and self.text is not None:
                self.heading, self.text = "".join(self.text).replace("¶", "").strip(), None
            elif tag in ("td", "th") and self.row is not None:
                self.row.append(" ".join("".join(self.text).split()))
                self.text = None
            elif tag == "tr" and self.rows is not None:
                self.rows.append(self.row)
            elif tag == "table":
                self.found[self.heading] = self.rows

        def handle_data(self, data):
            if self.text is not None:
                self.text.append(data)

    parser = Tables()
    parser.feed(page_html)
    return parser.found


def test_the_reference_gives_every_field_its_type_default_unit_and_allowed_values(site):
    """One table per model, each field in it or named as inherited unchanged; no pydantic internals
    shown; every member of a choice and every bound listed; every number of the measurement file
    with its unit."""
    from typing import get_args

    from wheeliekit.sweeps import spec

    generate = hooks()
    pages = {"options": [m for ms in generate._option_models().values() for m in ms],
             "study-spec": [spec.StudySpec, spec.Axis, spec.Grid, spec.Sampling, spec.LimitSearch, spec.Report]}
    for page, models in pages.items():
        page_html = (site / "reference" / f"{page}.html").read_text(encoding="utf-8")
        assert "PydanticUndefined" not in page_html and "typing." not in page_html
        tables = html_tables(page_html)
        for model in models:
            header, *rows = tables[model.__name__]
            assert header == ["field", "type", "default", "unit", "allowed", "meaning"], header
            cells = {row[0]: dict(zip(header, row)) for row in rows}
            for name, info in model.model_fields.items():
                if name not in cells:  # inherited unchanged: named under the table, with a link to it
                    assert f"<code>{name}</code>" in page_html.split(f'id="{model.__name__.lower()}"')[1]
                    continue
                row = cells[name]
                assert row["type"] and row["default"], (model.__name__, row)
                for member in generate._literals(info.annotation):
                    assert f'"{member}"' in row["allowed"] or str(member) in row["allowed"], (model.__name__, row)
                bounds = [m for m in info.metadata if type(m).__name__ in ("Ge", "Gt", "Le", "Lt")]
                assert len(bounds) <= row["allowed"].count("≥") + row["allowed"].count("≤") + \
                    row["allowed"].count(">") + row["allowed"].count("<"), (model.__name__, row)
                if model.__module__ == "wheeliekit.measure.spec" and generate._is_number(info.annotation):
                    assert row["unit"], (model.__name__, row)
    options = html_tables((site / "reference" / "options.html").read_text(encoding="utf-8"))
    rows = {row[0]: row for row in options["CentreOfMass"]}
    assert rows["scale_sigma"][3] == "m per unit" and rows["lines"][5] == "plumb lines, each [[x1, y1], [x2, y2]]"
    rows = {row[0]: row for row in options["CollocationOptions"]}
    assert rows["method"][4] == 'one of "trapezoidal", "hermite-simpson", "radau"'
    assert rows["tf_min"][3:5] == ["s", "> 0, ≤ 60"]
    assert get_args(spec.Sampling.model_fields["method"].annotation) == ("random", "lhs", "sobol")


def test_the_gallery_shows_every_example_and_the_fast_ones_figures(site):
    gallery = (site / "gallery.html").read_text(encoding="utf-8")
    scripts = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))
    assert len(scripts) >= 10
    for script in scripts:
        assert script.name in gallery, script.name
    figures = sorted(site.glob("gallery/*/*.html"))
    assert {f.parent.name for f in figures} >= {"01_liftoff_for_one_user", "03_fitting_table", "05_curb",
                                                  "06_certificate", "07_export_c", "08_firmware"}


WIDTH = 1280  # px: the browser window every page must fit

# What a reader of the page at WIDTH px would lose: the page wider than the window; a code block or
# any other box of the text that hides what overflows it; a code span of a table broken over two
# lines (the site's stylesheet keeps them whole); a field's name in the reference wrapped.
LAYOUT = """() => {
  const problems = [];
  const width = document.documentElement.scrollWidth;
  if (width > window.innerWidth) problems.push(`the page is ${width} px wide`);
  for (const e of document.querySelectorAll(".md-content *, pre > code")) {
    const overflow = getComputedStyle(e).overflowX;
    if (e.scrollWidth > e.clientWidth + 1 && overflow !== "auto" && overflow !== "scroll"
        && (overflow !== "visible" || e.matches("pre > code"))) {
      problems.push(`${e.tagName.toLowerCase()}.${e.className} clips ${e.scrollWidth - e.clientWidth} px`);
    }
  }
  for (const code of document.querySelectorAll("td code")) {
    if (code.getClientRects().length > 1) problems.push(`"${code.textContent}" broken over lines`);
  }
  for (const cell of document.querySelectorAll(".wk-fields td:first-child")) {
    const range = document.createRange();
    range.selectNodeContents(cell);
    const lines = new Set([...range.getClientRects()].map(r => Math.round(r.top)));
    if (lines.size > 1) problems.push(`the name "${cell.textContent}" wraps`);
  }
  return problems;
}"""


def test_every_page_opens_clean_and_fits_the_window_in_chromium(site):
    """Every page of the site (the gallery's figures too) from the file system, WIDTH px wide: no
    console error, no request off the folder, no dead internal link, and nothing of LAYOUT."""
    from conftest import CHROMIUM, CHROMIUM_ARGS, open_watched

    sync_api = pytest.importorskip("playwright.sync_api")
    pages = sorted(p for p in site.rglob("*.html") if p.name != "404.html")  # 404 is for a web server
    assert len(pages) >= 25
    problems = []
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for html in pages:
            page, errors, remote = open_watched(browser, html)
            page.set_viewport_size({"width": WIDTH, "height": 800})
            for href in page.eval_on_selector_all("a[href]", "els => els.map(e => e.href)"):
                url = urlparse(href)
                if url.scheme == "file" and not Path(unquote(url.path)).exists():
                    problems.append(f"{html.relative_to(site)}: dead link {href}")
            problems += [f"{html.relative_to(site)}: console {e}" for e in errors]
            problems += [f"{html.relative_to(site)}: request {r}" for r in remote]
            problems += [f"{html.relative_to(site)}: {p}" for p in page.evaluate(LAYOUT)]
            page.close()
        browser.close()
    assert not problems, problems[:10]


def test_the_layout_check_sees_a_wide_page_a_clipped_block_and_a_broken_name(site):
    """LAYOUT on the options page as built (nothing), then with a box wider than the window, a code
    block that hides its overflow, and the stylesheet's rules undone so that names break."""
    from conftest import CHROMIUM, CHROMIUM_ARGS, open_watched

    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page, errors, remote = open_watched(browser, site / "reference" / "options.html")
        page.set_viewport_size({"width": WIDTH, "height": 800})
        assert page.evaluate(LAYOUT) == []
        page.add_style_tag(content=".md-typeset pre > code { white-space: pre !important; overflow: hidden !important }"
                                   ".md-typeset table:not([class]) td code { white-space: normal !important;"
                                   " word-break: break-all !important }"
                                   ".md-typeset .wk-fields table:not([class]) td:first-child { white-space: normal"
                                   " !important; max-width: 3em }")
        page.evaluate("""() => { const wide = document.createElement("div");
                                 wide.style.width = "2000px"; wide.style.height = "1px";
                                 document.body.appendChild(wide);
                                 const block = document.createElement("pre");
                                 block.innerHTML = "<code>" + "a very long line ".repeat(40) + "</code>";
                                 document.querySelector("article").appendChild(block); }""")
        found = page.evaluate(LAYOUT)
        browser.close()
    assert any(p.startswith("the page is ") for p in found), found[:5]
    assert any(p.startswith("code.") and " clips " in p for p in found), found[:5]
    assert any("broken over lines" in p for p in found) and any(p.startswith("the name ") for p in found), found[:5]


def search_results(page, word: str) -> list[str]:
    """Type ``word`` into the search box of an opened page of the site: the results' links."""
    page.locator("input.md-search__input").click(timeout=20_000)  # shown once the worker runs
    page.keyboard.type(word)
    page.wait_for_selector("a.md-search-result__link", timeout=20_000)
    return page.eval_on_selector_all("a.md-search-result__link", "els => els.map(e => e.href)")


def test_the_search_box_finds_a_word_from_the_file_system_and_from_a_web_server(site):
    """Search opened from file:// (its worker in an iframe, its index a script) on the home page and
    on a page one folder down, and from a web server: "tipping" gives results, each a page of the
    site; nothing is fetched from off the folder."""
    import functools
    import threading
    from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

    from conftest import CHROMIUM, CHROMIUM_ARGS, open_watched

    sync_api = pytest.importorskip("playwright.sync_api")
    class Quiet(SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            for html in (site / "index.html", site / "how-to" / "curbs.html"):
                page, errors, remote = open_watched(browser, html)
                found = search_results(page, "tipping")
                assert found and not errors and not remote, (html.name, found, errors, remote)
                for href in found:
                    url = urlparse(href)
                    assert url.scheme == "file" and Path(unquote(url.path)).is_file(), href
                page.close()
            page = browser.new_page()
            page.goto(f"http://127.0.0.1:{server.server_port}/how-to/curbs.html", wait_until="load")
            found = search_results(page, "tipping")
            assert found
            for href in found:
                url = urlparse(href)
                assert url.netloc == f"127.0.0.1:{server.server_port}", href
                assert (site / unquote(url.path).lstrip("/")).is_file(), href
            browser.close()
    finally:
        server.shutdown()


# a pointer to the documentation: its page's path in the repository (in the built site the same path,
# .html), optionally a section: docs/explanations/readings.md, 'The trunk model'
POINTER = re.compile(r"docs/([\w/-]+\.md)(?:, (?:'([^']+)'|\"([^\"]+)\"))?")


def _sections(page: Path) -> list[str]:
    """What a pointer may name on a page: its headings and its bold terms, as written."""
    text = page.read_text(encoding="utf-8")
    return re.findall(r"^#+ (.+)$", text, re.MULTILINE) + re.findall(r"\*\*(.+?)\*\*", text)


def test_every_pointer_to_the_documentation_resolves():
    """The package (its code and docstrings, and what it writes, as the recorded reproduction table
    has it) and the documentation's pages point to the documentation, never to the README, whose
    sections moved there (and a user who installed the package has no README): every page named
    exists, and a section named with it is a heading or a bold term of that page."""
    texts = {path.relative_to(ROOT): path.read_text(encoding="utf-8")
             for pattern in ("wheeliekit/**/*.py", "wheeliekit/**/*.c", "docs/**/*.md") for path in ROOT.glob(pattern)}
    with RECORDED.open(encoding="utf-8") as handle:
        texts[RECORDED.relative_to(ROOT)] = "\n".join(" ".join(row) for row in csv.reader(handle))
    problems, pointers = [], 0
    for where, text in texts.items():
        if "README" in text:
            problems.append(f"{where}: points to the README")
        for found in POINTER.finditer(text):
            pointers += 1
            page, section = ROOT / "docs" / found.group(1), found.group(2) or found.group(3)
            if not page.is_file():
                problems.append(f"{where}: {found.group(0)}: no such page")
            elif section and not any(section in s for s in _sections(page)):
                problems.append(f"{where}: {found.group(0)}: no such section")
    assert pointers >= 15 and not problems, problems
