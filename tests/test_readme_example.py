"""The README's ten-line Python example runs as printed (from an empty folder) and says what it claims."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    code = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)[0]
    assert len(code.strip().splitlines()) <= 10
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    tau_nf, line = capsys.readouterr().out.splitlines()[:2]
    J, peak, tf = map(float, line.split())
    assert 55.0 < float(tau_nf) < 70.0 and peak <= 70.0 + 1e-6 and 0.5 <= tf <= 5.0 and J > 0
    assert (tmp_path / "my-liftoff.csv").exists()
