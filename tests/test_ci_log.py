"""A red run names what it ran on: the test log's first and last lines give the version of every
runtime and test dependency, whatever the verbosity (CI runs with -q, which hides pytest's header)."""

import importlib.metadata
import subprocess
import sys

from conftest import ROOT, declared_dependencies


def test_the_log_names_every_dependency_and_its_version():
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "--collect-only", "-p", "no:cacheprovider",
                           "tests/test_layers.py"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    lines = [line for line in done.stdout.splitlines() if line.startswith("versions: ")]
    assert len(lines) == 2 and done.stdout.lstrip().startswith("versions: "), done.stdout[:500]
    names = declared_dependencies()
    assert {"casadi", "numpy", "scipy", "pandas", "plotly", "cvxpy", "distributed", "pydantic", "typer"} <= set(
        names["runtime"]) and "pytest" in names["test"]
    for name in names["runtime"] + names["test"]:
        assert f"{name} {importlib.metadata.version(name)}" in lines[0], name
    assert f"Python {sys.version.split()[0]}" in lines[0]
