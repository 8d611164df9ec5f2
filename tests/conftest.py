import os
import re
import shutil
import subprocess
import sys
import venv
from dataclasses import dataclass
from pathlib import Path

import pytest

# The optimal-control problems evaluate their kernels as CasADi SX in the tests: each problem
# structure the suite builds (dozens of meshes) would otherwise be compiled once, for nothing the
# results show (the native kernels give the same iterates: tests/ocp/test_staged.py checks them).
os.environ.setdefault("WHEELIEKIT_NATIVE_OCP", "0")

from wheeliekit.models import compose  # noqa: E402
from wheeliekit.ocp import solve_liftoff  # noqa: E402
from wheeliekit.params import preset  # noqa: E402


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
