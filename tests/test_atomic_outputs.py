"""Nothing half-written is trusted: commands killed at random instants leave each output whole or
absent (a hidden ``.partial`` leftover at most), and a params file written by wheeliekit that was cut
short is refused by ``--params`` in one line."""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from wheeliekit.cli import main
from wheeliekit.files import PARTIAL_SUFFIX

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _command(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "wheeliekit", *args], cwd=cwd, env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _outputs(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _whole_or_absent(folder: Path, reference: dict[str, bytes]) -> list[str]:
    """The files of a killed run that are neither a hidden leftover nor whole: equal to the reference
    run's bytes (a page's, which carries its time, must end where a page ends)."""
    bad = []
    for name, data in _outputs(folder).items():
        base = os.path.basename(name)
        if base.startswith(".") and base.endswith(PARTIAL_SUFFIX):
            continue
        if name.endswith(".html"):
            if not data.rstrip().endswith(b"</html>"):
                bad.append(name)
        elif data != reference.get(name):
            bad.append(name)
    return bad


def _kill_at_random_instants(tmp_path, args, kills, seed):
    """Run ``args`` once whole (the reference and its duration T), then ``kills`` times killed with
    SIGKILL at instants drawn over [0.3 T, 1.05 T], where the writing happens; returns the files of
    killed runs that a reader would take for whole ones but are not."""
    ref = tmp_path / "reference"
    ref.mkdir()
    start = time.monotonic()
    assert _command([*args, "--out", "out"], ref).wait(timeout=300) == 0
    duration = time.monotonic() - start
    reference = _outputs(ref / "out")
    rng, bad = random.Random(seed), []
    for k in range(kills):
        here = tmp_path / f"killed{k}"
        here.mkdir()
        proc = _command([*args, "--out", "out"], here)
        time.sleep(rng.uniform(0.3, 1.05) * duration)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        if (here / "out").exists():
            bad += [f"kill {k}: {name}" for name in _whole_or_absent(here / "out", reference)]
    return bad


def test_measure_killed_while_writing_leaves_no_partial_file(tmp_path):
    template = subprocess.run([sys.executable, "-m", "wheeliekit", "measure", "--template"], env=ENV,
                              capture_output=True, text=True, check=True).stdout
    (tmp_path / "m.toml").write_text(template)
    assert _kill_at_random_instants(tmp_path, ["measure", str(tmp_path / "m.toml")], kills=8, seed=1) == []


@pytest.mark.slow
def test_liftoff_killed_while_writing_leaves_no_partial_file(tmp_path):
    assert _kill_at_random_instants(tmp_path, ["liftoff"], kills=6, seed=2) == []


@pytest.mark.slow
def test_fitting_killed_while_writing_leaves_no_partial_file(tmp_path):
    args = ["fitting", "--offsets", "0:0.02:2"]
    assert _kill_at_random_instants(tmp_path, args, kills=5, seed=3) == []


def _refused(path: Path, capsys) -> tuple[int, str]:
    code = main(["liftoff-torque", "--params", str(path), "--json"])
    err = capsys.readouterr().err
    return code, err


def _every_cut(text: str) -> list[str]:
    """Every line prefix of ``text`` and cuts inside lines (every 7th character)."""
    lines = text.splitlines(keepends=True)
    cuts = ["".join(lines[:k]) for k in range(len(lines))]
    return cuts + [text[:n] for n in range(1, len(text) - 1, 7)]


def test_every_cut_of_a_measured_params_file_is_refused(tmp_path, capsys):
    """measure's params.toml cut at any line (and inside lines) is refused by --params with exit 2 and
    one line naming the file; the whole file is read."""
    template = tmp_path / "m.toml"
    assert main(["measure", "--template"]) == 0
    template.write_text(capsys.readouterr().out)
    assert main(["measure", str(template), "--out", str(tmp_path / "o"), "--json"]) == 0
    capsys.readouterr()
    text = (tmp_path / "o" / "params.toml").read_text()
    whole = tmp_path / "whole.toml"
    whole.write_text(text)
    assert _refused(whole, capsys)[0] == 0
    cut = tmp_path / "cut.toml"
    accepted = []
    for prefix in _every_cut(text):
        cut.write_text(prefix)
        code, err = _refused(cut, capsys)
        if code != 2 or err.count("\n") != 1 or "cut.toml" not in err:
            accepted.append((len(prefix), code, err[-200:]))
    assert accepted == []


def test_every_cut_of_an_identified_params_file_is_refused(tmp_path, capsys):
    from wheeliekit.reports.identify_pages import identified_toml

    result = SimpleNamespace(names=["chair.frame_inertia", "reading.jc_scale", "user.offset"],
                             values=np.array([1.4, 1.25, 0.01]), se=np.array([0.05, 0.02, 0.002]),
                             correlation=np.array([[1, 0.3, 0.1], [0.3, 1, -0.2], [0.1, -0.2, 1]]))
    from wheeliekit.params import preset

    text = identified_toml(result, preset("agile2009-nominal"))
    whole = tmp_path / "identified.toml"
    whole.write_text(text)
    assert _refused(whole, capsys)[0] == 0
    cut, accepted = tmp_path / "cut.toml", []
    for prefix in _every_cut(text):
        cut.write_text(prefix)
        code, err = _refused(cut, capsys)
        if code != 2 or err.count("\n") != 1:
            accepted.append((len(prefix), code, err[-200:]))
    assert accepted == []


class _Crash(BaseException):
    """A kill in the middle of a write (not an Exception: nothing catches it on the way out)."""


def _crashing_writes(monkeypatch, n: int) -> None:
    """Make the ``n``-th file write of the process stop half-way: the file is cut to half its bytes and
    the process is 'killed' (_Crash) — what SIGKILL does between two write() calls."""
    import pathlib

    import pandas as pd

    count = [0]

    def wrap(original, target_of):
        def write(self, *args, **kwargs):
            out = original(self, *args, **kwargs)
            count[0] += 1
            if count[0] == n:
                target = Path(target_of(self, args, kwargs))
                os.truncate(target, target.stat().st_size // 2)
                raise _Crash()
            return out
        return write

    monkeypatch.setattr(pathlib.Path, "write_text", wrap(pathlib.Path.write_text, lambda s, a, k: s))
    monkeypatch.setattr(pathlib.Path, "write_bytes", wrap(pathlib.Path.write_bytes, lambda s, a, k: s))
    monkeypatch.setattr(pd.DataFrame, "to_csv", wrap(pd.DataFrame.to_csv, lambda s, a, k: a[0] if a else k["path_or_buf"]))
    monkeypatch.setattr(pd.DataFrame, "to_parquet", wrap(pd.DataFrame.to_parquet, lambda s, a, k: a[0] if a else k["path"]))


@pytest.mark.parametrize("command", ["measure", "liftoff"])
def test_a_write_cut_half_way_leaves_every_output_whole_or_absent(tmp_path, monkeypatch, capsys, command):
    """Each write of the command in turn is cut half-way and the process 'killed' there: every output
    file present afterwards is the whole one (as a run that was not cut writes it) or absent."""
    args = ["liftoff"]
    if command == "measure":
        assert main(["measure", "--template"]) == 0
        (tmp_path / "m.toml").write_text(capsys.readouterr().out)
        args = ["measure", str(tmp_path / "m.toml")]
    assert main([*args, "--out", str(tmp_path / "reference"), "--json"]) == 0
    capsys.readouterr()
    reference = _outputs(tmp_path / "reference")
    bad, n = [], 1
    while True:
        out = tmp_path / f"cut{n}"
        with monkeypatch.context() as patch:
            _crashing_writes(patch, n)
            try:
                main([*args, "--out", str(out), "--json"])
                finished = True
            except _Crash:
                finished = False
        capsys.readouterr()
        if out.exists():
            bad += [f"write {n}: {name}" for name in _whole_or_absent(out, reference)]
        if finished:  # no n-th write: every write was cut once
            break
        n += 1
    assert n > 4 and bad == []
