import html as html_module
import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
import venv
from dataclasses import dataclass
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

# The optimal-control problems evaluate their kernels as CasADi SX in the tests: each problem
# structure the suite builds (dozens of meshes) would otherwise be compiled once, for nothing the
# results show (the native kernels give the same iterates: tests/ocp/test_staged.py checks them).
os.environ.setdefault("WHEELIEKIT_NATIVE_OCP", "0")

from wheeliekit.models import compose  # noqa: E402
from wheeliekit.ocp import solve_liftoff  # noqa: E402
from wheeliekit.params import preset  # noqa: E402


def declared_dependencies() -> dict[str, list[str]]:
    """The names of the runtime and test dependencies pyproject.toml declares, markers applied
    (tomli only below Python 3.11): {"runtime": [...], "test": [...]}."""
    from packaging.requirements import Requirement

    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    groups = {"runtime": project["dependencies"], "test": project["optional-dependencies"]["test"]}
    return {group: [r.name for r in map(Requirement, texts) if r.marker is None or r.marker.evaluate()]
            for group, texts in groups.items()}


def dependency_versions() -> str:
    """One line naming the Python and the installed version of every declared dependency, so that
    a red run names what it ran on."""
    def version(name):
        try:
            return importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return "(not installed)"

    parts = [f"Python {sys.version.split()[0]}"]
    parts += [f"{group}: " + ", ".join(f"{name} {version(name)}" for name in names)
              for group, names in declared_dependencies().items()]
    return "versions: " + "; ".join(parts)


def pytest_sessionstart(session):
    """Print the dependency versions first, whatever the verbosity (``-q`` hides pytest's header)."""
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.write_line(dependency_versions())


def pytest_terminal_summary(terminalreporter):
    """And last, beside the counts, where a red run is read."""
    terminalreporter.write_line(dependency_versions())


@pytest.fixture(scope="session")
def nominal():
    return preset("agile2009-nominal")


@pytest.fixture(scope="session")
def nominal_body(nominal):
    return compose(nominal)


@pytest.fixture(scope="session")
def nominal_liftoff(nominal):
    return solve_liftoff(nominal)


def report(name, published, ours, tol):
    """The reproduction line every published-number test prints: published, ours, tolerance."""
    print(f"{name}: published {published}, ours {ours:.6g}, tolerance {tol}")


ROOT = Path(__file__).resolve().parents[1]
# Debian's Chromium for the browser tests (report pages, the documentation site)
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def open_watched(browser, path: Path):
    """A new browser page at ``path`` recording its console errors and every request off the file
    system: (page, errors, requests)."""
    page = browser.new_page()
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: requests.append(r.url)
            if not r.url.startswith(("file:", "data:", "about:", "blob:")) else None)
    page.goto(path.as_uri(), wait_until="load")
    return page, errors, requests


def open_clean(browser, path: Path, min_charts: int = 0):
    """Open ``path`` (open_watched) and check it rendered whole: at least ``min_charts`` charts,
    every Plotly chart drawn, every table with rows, no console error, no request off the file
    system. Returns the page (the caller closes it)."""
    page, errors, requests = open_watched(browser, path)
    page.wait_for_timeout(300)
    charts = page.locator("div[data-chart=plotly]")
    assert charts.count() >= min_charts, f"{path.name}: {charts.count()} charts"
    for k in range(charts.count()):
        assert charts.nth(k).locator(".main-svg").count() > 0, f"{path.name}: chart {k} not drawn"
    tables = page.locator("table")
    for k in range(tables.count()):
        assert tables.nth(k).locator("tbody tr").count() > 0, f"{path.name}: table {k} empty"
    assert not errors, f"{path.name}: console errors {errors[:3]}"
    assert not requests, f"{path.name}: network requests {requests[:3]}"
    return page


_SPEC = re.compile(r'<script type="application/json" id="[^"]*-spec">(.*?)</script>', re.S)
_HIDDEN = re.compile(r"<(script|style)\b.*?</\1>", re.S | re.I)


def page_figures(page_html: str) -> list[dict]:
    """The Plotly figures of a rendered page, decoded from their JSON blocks: what the browser draws.
    A figure's text is read here, never as a substring of the serialised page (a serialiser may
    escape any character, as plotly 7's JSON engine escapes every non-ASCII one)."""
    return [json.loads(block) for block in _SPEC.findall(page_html)]


def figure_labels(figure: dict) -> set[str]:
    """Every label a reader sees on a decoded figure: the title, axis and colour-bar titles,
    the legend's title, annotations and trace names (the template's strings excluded)."""
    labels: set[str] = set()

    def walk(node, key=""):
        if isinstance(node, dict):
            for k, v in node.items():
                if k != "template":
                    walk(v, k)
        elif isinstance(node, list):
            for v in node:
                walk(v, key)
        elif isinstance(node, str) and key in ("text", "name", "title"):
            labels.add(node)

    walk(figure.get("layout", {}))
    for trace in figure.get("data", []):
        walk({k: trace[k] for k in ("name", "colorbar", "title") if k in trace})
    return labels


def visible_text(page_html: str) -> str:
    """A page's text as a reader sees it: scripts and styles dropped, tags removed, entities
    decoded, runs of white space made one space."""
    text = re.sub(r"<[^>]+>", " ", _HIDDEN.sub(" ", page_html))
    return re.sub(r"\s+", " ", html_module.unescape(text))


def readme_first_command() -> str:
    """The README's first command: the first line of its first bash block."""
    block = re.search(r"```bash\n(.*?)\n", (ROOT / "README.md").read_text(encoding="utf-8"))
    return block.group(1).strip()


@dataclass(frozen=True)
class Installed:
    """The built wheel installed into a fresh virtual environment, and the main job's report."""

    bin: Path
    report: Path
    log: str

    def run(self, *args: str, cwd: Path) -> subprocess.CompletedProcess:
        env = {**os.environ, "PATH": f"{self.bin}{os.pathsep}{os.environ['PATH']}"}
        env.pop("PYTHONPATH", None)
        return subprocess.run([str(self.bin / "wheeliekit"), *args], cwd=cwd, env=env,
                              capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="session")
def installed(tmp_path_factory) -> Installed:
    """Build the wheel, install it (with its dependencies) into a fresh venv, and from an empty
    folder run the README's first command with `pip install .` pointed at that wheel — what a new
    user does after cloning. Tests that import the source tree cannot see a file the wheel omits."""
    tmp = tmp_path_factory.mktemp("installed")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp / "dist"), str(ROOT)],
                   check=True, capture_output=True, timeout=300)
    wheel = next((tmp / "dist").glob("wheeliekit-*.whl"))
    venv.create(tmp / "venv", with_pip=True)
    bin_dir = tmp / "venv" / "bin"
    command = readme_first_command()
    assert command.startswith("pip install . && "), command
    empty = tmp / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env['PATH']}"
    shell = command.replace("pip install .", f"pip install -q {wheel}", 1)
    done = subprocess.run(["bash", "-c", shell], cwd=empty, env=env, capture_output=True, text=True,
                          timeout=1800)
    assert done.returncode == 0, done.stderr[-3000:]
    out = re.search(r"--out (\S+)", command).group(1)
    return Installed(bin_dir, empty / out, done.stdout + done.stderr)
