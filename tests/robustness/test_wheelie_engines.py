"""`simulate wheelie --engine`: batch by default for a family or the grid, exact for one case;
both write the same files and give the same verdicts (J_rise within 0.5 %)."""

import json

from wheeliekit.cli import main


def run(capsys, *args):
    code = main(["simulate", "wheelie", *args, "--json"])
    return code, json.loads(capsys.readouterr().out) if code == 0 else None


def test_a_family_runs_batch_by_default_and_agrees_with_exact(tmp_path, capsys):
    code, batch = run(capsys, "--family", "offset", "--torque-max", "100", "--out", str(tmp_path / "b"))
    assert code == 0 and batch["engine"] == "batch"
    code, exact = run(capsys, "--family", "offset", "--torque-max", "100", "--engine", "exact",
                      "--out", str(tmp_path / "e"))
    assert code == 0 and exact["engine"] == "exact"
    for b, e in zip(batch["cases"], exact["cases"]):
        rel = abs(b["J_rise"] / e["J_rise"] - 1)
        print(f"offset {b['value']}: {b['reason']} / {e['reason']}, J_rise {b['J_rise']:.6g} / {e['J_rise']:.6g} "
              f"(rel {rel:.1e}, tol 5e-3)")
        assert (b["stable"], b["reason"]) == (e["stable"], e["reason"]) and rel < 5e-3
    for folder in ("b", "e"):  # the same outputs, series included
        assert {p.name for p in (tmp_path / folder).iterdir()} >= {"summary.csv", "series.csv", "wheelie.html"}


def test_one_case_runs_exact_by_default(tmp_path, capsys):
    code, payload = run(capsys, "--scenario", "rise", "--out", str(tmp_path))
    assert code == 0 and payload["engine"] == "exact" and len(payload["cases"]) == 1


def test_an_unknown_engine_is_refused(tmp_path, capsys):
    assert main(["simulate", "wheelie", "--engine", "rk4", "--out", str(tmp_path)]) == 2
    assert "unknown engine 'rk4'" in capsys.readouterr().err
