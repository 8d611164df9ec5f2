"""The documentation site builds with `mkdocs build` as the README gives it, with no warning (every
page, the generated reference), and every page opens clean in Chromium from the file system: no
console error, no request off the folder, no internal link that leads nowhere."""

import os
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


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
    """The check the site fixture makes, on a small site with the same theme, plugins and Markdown
    (no hooks, not strict): a page with a planted reference link to nowhere is reported, and the
    same text in a table made as the hook makes the reference's tables is not."""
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
    (docs / "planted.md").write_text(f"# Planted\n\n{text}\n", encoding="utf-8")
    code, problems, log = build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert code == 0, log[-2000:]
    assert len(problems) == 1 and "planted.md" in problems[0] and "'unit'" in problems[0], problems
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


def test_the_gallery_shows_every_example_and_the_fast_ones_figures(site):
    gallery = (site / "gallery.html").read_text(encoding="utf-8")
    scripts = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))
    assert len(scripts) >= 10
    for script in scripts:
        assert script.name in gallery, script.name
    figures = sorted(site.glob("gallery/*/*.html"))
    assert {f.parent.name for f in figures} >= {"01_liftoff_for_one_user", "03_fitting_table", "05_curb",
                                                  "06_certificate", "07_export_c", "08_firmware"}


def test_every_page_opens_clean_in_chromium(site):
    from conftest import CHROMIUM, CHROMIUM_ARGS, open_watched

    sync_api = pytest.importorskip("playwright.sync_api")
    pages = sorted(p for p in site.rglob("*.html") if p.name != "404.html")  # 404 is for a web server
    assert len(pages) >= 25
    problems = []
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for html in pages:
            page, errors, remote = open_watched(browser, html)
            for href in page.eval_on_selector_all("a[href]", "els => els.map(e => e.href)"):
                url = urlparse(href)
                if url.scheme == "file" and not Path(unquote(url.path)).exists():
                    problems.append(f"{html.relative_to(site)}: dead link {href}")
            problems += [f"{html.relative_to(site)}: console {e}" for e in errors]
            problems += [f"{html.relative_to(site)}: request {r}" for r in remote]
            page.close()
        browser.close()
    assert not problems, problems[:10]
