"""The gallery's slow scripts run as printed (the fast ones run in every build of the documentation
site: tests/test_docs_site.py)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.slow
@pytest.mark.parametrize("name, figure", [("02_population_sweep", "results.html"),
                                          ("04_robust_gains", "robust_tuning.html")])
def test_a_slow_example_writes_its_figure(tmp_path, name, figure):
    done = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), str(tmp_path / "out")], cwd=tmp_path,
                          capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr[-1500:]
    assert (tmp_path / "out" / figure).exists() and "figure:" in done.stdout
