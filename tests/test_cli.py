import json
import re

import pytest

from conftest import page_figures, report, visible_text
from wheeliekit.cli import main

LIFTOFF_KEYS = {"J", "peak_torque", "t_final", "phi0", "rise_time", "wheel_angle_final", "status",
                "method", "nodes", "solve_time_s", "params"}
COEFFICIENTS = {"Mc", "Jc", "l", "R", "Mr", "JR", "g", "phi0", "slope"}


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_liftoff_json_is_one_object_and_writes_files(tmp_path, capsys):
    out_dir = tmp_path / "o"
    code, out, err = run(capsys, "liftoff", "--json", "--out", str(out_dir), "--nodes", "60")
    assert code == 0
    payload = json.loads(out)  # exactly one JSON document on stdout
    assert LIFTOFF_KEYS <= payload.keys() and set(payload["params"]) == COEFFICIENTS
    assert payload["params"]["Mr"] == pytest.approx(5.08) and payload["nodes"] == 60
    assert (out_dir / "trajectory.csv").exists() and (out_dir / "liftoff.html").exists()
    assert (out_dir / "trajectory.columns.csv").read_text().startswith("name,unit,meaning")


def test_liftoff_user_options(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff", "--json", "--out", str(tmp_path), "--mass", "90",
                       "--stature", "1.9", "--offset", "0.05", "--method", "radau", "--nodes", "40")
    assert code == 0
    payload = json.loads(out)
    assert payload["method"] == "radau" and payload["params"]["Mc"] == pytest.approx(90 + 12.7)


def test_liftoff_params_file(tmp_path, capsys):
    f = tmp_path / "me.toml"
    f.write_text("[user]\nmass = 60\n")
    code, out, _ = run(capsys, "liftoff", "--json", "--params", str(f), "--out", str(tmp_path / "o"),
                       "--nodes", "40")
    assert code == 0 and json.loads(out)["params"]["Mc"] == pytest.approx(72.7)


def test_liftoff_torque_json(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff-torque", "--json")
    payload = json.loads(out)
    assert code == 0
    assert {"tau_liftoff", "accel_liftoff", "dx_cg", "h_cg", "M_total"} <= payload.keys()
    code, out, _ = run(capsys, "liftoff-torque", "--map", "--json", "--out", str(tmp_path))
    assert json.loads(out)["map"]["points"] == 31 * 21
    assert (tmp_path / "liftoff_torque_map.html").exists()


def test_liftoff_torque_for_a_client_shows_the_clients_values_not_table_1(capsys):
    """Paper Table 1 describes the paper's user: beside anyone else it compares two people."""
    code, out, _ = run(capsys, "liftoff-torque", "--mass", "90", "--offset", "0.03")
    assert code == 0 and "Lift-off torque, your user: 90 kg, 1.75 m" in " ".join(out.split())
    assert "offset +0.03 m" in " ".join(out.split())
    assert "published" not in out and "65.2" in out and "Table 1" not in out
    code, out, _ = run(capsys, "liftoff-torque", "--mass", "90", "--json")
    assert code == 0 and "table1" not in json.loads(out)
    code, out, _ = run(capsys, "liftoff-torque", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["table1"][0]["published"] == 87.7 and payload["solved_for"].startswith(
        "agile2009-nominal: 75 kg")


def test_tune_json(capsys):
    code, out, _ = run(capsys, "tune", "--json", "--nodes", "60")
    payload = json.loads(out)
    assert code == 0 and {"K", "J", "J_open", "status"} <= payload.keys() and len(payload["K"]) == 3


def test_simulate_family_json(tmp_path, capsys):
    code, out, _ = run(capsys, "simulate", "wheelie", "--family", "stature", "--gains", "lqr",
                       "--json", "--out", str(tmp_path))
    cases = json.loads(out)["cases"]
    assert code == 0 and [c["value"] for c in cases] == ["1.6", "1.75", "1.9"]
    assert all(c["stable"] for c in cases) and sum(c["nominal"] for c in cases) == 1


@pytest.mark.parametrize("controller", ["pi", "lqr", "smc"])
def test_design_json(capsys, controller):
    code, out, _ = run(capsys, "design", "--plant", "thesis-linear", "--controller", controller,
                       "--mode", "freerun", "--json")
    payload = json.loads(out)
    assert code == 0
    assert len(payload["K"]) == 2 and len(payload["K"][0]) == 3  # freerun: (ω, θ̇3, θ3)
    assert len(payload["Ki"]) == 2 and len(payload["Ki"][0]) == 2
    assert all(len(p) == 2 for p in payload["poles"])
    if controller == "smc":
        assert len(payload["surface"]) == 3 and len(payload["equivalent_control"]) == 3


def test_design_discrete(capsys):
    code, out, _ = run(capsys, "design", "--controller", "lqr", "--mode", "indoor", "--discrete", "0.02", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["Ts"] == 0.02 and all(abs(complex(*p)) < 1 for p in payload["poles"])


def test_simulate_balance_json(tmp_path, capsys):
    code, out, _ = run(capsys, "simulate", "balance", "--controller", "smc", "--mode", "joystick",
                       "--scenario", "initial-tilt", "--out", str(tmp_path), "--json")
    payload = json.loads(out)
    assert code == 0 and payload["stable"] is True
    assert {"stable", "max_abs_theta3", "max_abs_voltage", "final_state"} <= payload.keys()
    assert (tmp_path / "balance.csv").exists() and (tmp_path / "balance.html").exists()


def test_reproduce_designs(tmp_path, capsys):
    code, out, _ = run(capsys, "reproduce-designs", "--out", str(tmp_path), "--json")
    payload = json.loads(out)
    assert code == 0 and payload["within"] == payload["judged"] > 100


def test_robust_certify_json(capsys):
    code, out, _ = run(capsys, "robust", "certify", "--controller", "lqr", "--mode", "indoor",
                       "--box", "m4=70:100", "--points", "3", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["certified"] and payload["verified_in_numpy"]
    assert payload["region_nominal"]["certified"] and payload["region_verified_in_numpy"]


def test_robust_certify_wheelie_writes_the_certificate(tmp_path, capsys):
    code, out, _ = run(capsys, "robust", "certify", "--plant", "wheelie", "--controller", "paper",
                       "--points", "2", "--torque-max", "60", "--out", str(tmp_path), "--json")
    payload = json.loads(out)
    assert code == 0 and payload["certified"] and payload["region_reach_nominal"] > 0.2
    assert {"certificate.json", "systems.csv", "systems.columns.csv", "certificate.html"} <= {p.name for p in tmp_path.iterdir()}


@pytest.mark.parametrize("args", [
    ["liftoff", "--mass", "-3"], ["liftoff", "--nodes", "2"], ["liftoff", "--method", "euler"],
    ["liftoff", "--preset", "nope"], ["liftoff", "--params", "/no/such.toml"],
    ["liftoff", "--mass", "abc"], ["liftoff", "--bogus"], ["liftoff", "--torque-max", "-1"],
    ["liftoff-torque", "--map", "--stature", "3"], ["nosuch"],
    ["simulate", "wheelie", "--family", "height"], ["simulate", "wheelie", "--gains", "pid"],
    ["simulate", "wheelie", "--scenario", "seed001"], ["simulate", "wheelie", "--torque-max", "0"],
    ["tune", "--settle-time", "9"],
    ["design", "--controller", "pid"], ["design", "--mode", "outdoor"], ["design", "--plant", "x"],
    ["design", "--discrete", "-1"], ["simulate", "balance", "--scenario", "moon"],
    ["simulate", "balance", "--plant", "thesis-linear"],
    ["robust", "certify", "--box", "m4=120:60"], ["robust", "certify", "--box", "weight=1:2"],
    ["robust", "certify", "--plant", "wheelie", "--box", "user.mass=10:90"],
    ["robust", "certify", "--plant", "wheelie", "--controller", "smc"], ["robust", "certify", "--plant", "moon"],
    ["robust", "certify", "--torque-max", "0"],
    ["robust", "synthesize", "--kind", "magic"],
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, args):
    out_dir = tmp_path / "never"
    takes_out = args[0] not in ("nosuch", "design", "robust")
    code, out, err = run(capsys, *args, *(["--out", str(out_dir)] if takes_out else []))
    assert code == 2
    assert out == "" and len(err.strip().splitlines()) == 1 and err.startswith("wheeliekit: error:")
    assert not out_dir.exists()


def test_liftoff_failed_solve_prints_no_solution_and_exits_1(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff", "--torque-max", "20", "--json", "--out", str(tmp_path / "j"))
    payload = json.loads(out)
    assert code == 1 and payload["success"] is False and payload["status"] != "Solve_Succeeded"
    assert all(payload[k] is None for k in ("J", "peak_torque", "rise_time", "t_final", "wheel_angle_final"))
    assert payload["message"].startswith("IPOPT ") and payload["last_iterate"]["peak_torque"] > 0
    code, out, _ = run(capsys, "liftoff", "--torque-max", "20", "--out", str(tmp_path / "t"))
    assert code == 1 and "no solution" in out and "J [N²·s]" not in out and "rise time [s]" not in out



THE_CLIENT = ("--mass", "82", "--stature", "1.83", "--offset", "0.03", "--torque-max", "70", "--nodes", "40")


def test_liftoff_names_the_user_and_gives_the_active_bounds_the_headroom_and_the_travel(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff", *THE_CLIENT, "--json", "--out", str(tmp_path / "j"))
    payload = json.loads(out)
    assert code == 0 and payload["solved_for"].startswith("your user: 82 kg, 1.83 m, shoulder–axle offset +0.03 m")
    assert payload["tau_liftoff"] == pytest.approx(62.3, abs=0.05) and payload["torque_max"] == 70.0
    assert payload["torque_headroom"] == pytest.approx(70.0 - payload["tau_liftoff"])
    assert 0.2 < payload["time_at_torque_bound_s"] < 0.45 and payload["time_at_phi_ddot_bound_s"] is None
    assert payload["tf_at_bound"] is True and payload["tf_max"] == 5.0
    assert payload["travel_m"] == pytest.approx(payload["params"]["R"] * payload["wheel_angle_final"])
    assert payload["travel_m"] == pytest.approx(2.95, abs=0.02)
    code, out, _ = run(capsys, "liftoff", *THE_CLIENT, "--out", str(tmp_path / "t"))
    assert code == 0 and "Lift-off, your user: 82 kg, 1.83 m" in out and "agile2009-nominal" in out
    for text in ("lift-off torque τ_nf [N·m]", "torque headroom, bound − τ_nf [N·m]", "time at the torque bound [s]",
                 "t_final at --tf-max", "yes: the bound 5 s is active", "travel R·θ(tf) [m]", "(at the bound)"):
        assert text in out, text
    code, out, _ = run(capsys, "liftoff", "--nodes", "40", "--json", "--phi-ddot-max", "2",
                       "--out", str(tmp_path / "p"))
    payload = json.loads(out)
    assert payload["solved_for"].startswith("agile2009-nominal: 75 kg") and payload["torque_max"] is None
    assert payload["torque_headroom"] is None and payload["time_at_torque_bound_s"] is None
    assert payload["time_at_phi_ddot_bound_s"] > 0.05


def test_liftoff_uncertainty_gives_one_tau_row_with_its_sd(tmp_path, capsys):
    u = tmp_path / "u.toml"
    u.write_text('[uncertainty]\n"user.offset" = 0.01\n')
    code, out, _ = run(capsys, "liftoff", *THE_CLIENT, "--uncertainty", str(u), "--out", str(tmp_path / "o"))
    assert code == 0 and out.count("lift-off torque τ_nf") == 1 and "lift-off torque τ_nf [N·m] (±1 sd)" in out
    assert re.search(r"torque headroom, bound − τ_nf \[N·m\] *│ *\d\.\d+ ± \d", out) and "uncertain parameters" in out
    code, out, _ = run(capsys, "liftoff", *THE_CLIENT, "--uncertainty", str(u), "--json")
    payload = json.loads(out)
    assert payload["uncertainty"]["tau_liftoff"]["value"] == pytest.approx(payload["tau_liftoff"])


def test_liftoff_params_file_is_named_in_the_title(tmp_path, capsys):
    f = tmp_path / "client.toml"
    f.write_text("[user]\nmass = 60\n")
    code, out, _ = run(capsys, "liftoff", "--params", str(f), "--nodes", "40", "--out", str(tmp_path / "o"))
    assert code == 0 and "Lift-off, client.toml: 60 kg, 1.75 m" in out
    html = (tmp_path / "o" / "liftoff.html").read_text(encoding="utf-8")
    assert "params file client.toml" in visible_text(html)

# -- the trunk model ------------------------------------------------------------------------------

def test_liftoff_trunk_json_adds_the_trunk_fields(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff", "--model", "trunk", "--hip-torque-max", "50", "--trunk-range",
                       "0:0.52", "--nodes", "30", "--json", "--out", str(tmp_path))
    payload = json.loads(out)
    assert code == 0 and payload["model"] == "trunk" and payload["success"]
    assert {"peak_hip_torque", "trunk_start_s", "psi_range_used", "psi_range_allowed"} <= payload.keys()
    assert payload["psi_range_allowed"] == [0.0, 0.52] and payload["peak_hip_torque"] <= 50 + 1e-6
    assert payload["J"] < payload["locked"]["J"] and payload["limits"]["hip_torque_max"] == 50
    html = (tmp_path / "liftoff.html").read_text(encoding="utf-8")
    text = visible_text(html)
    assert (tmp_path / "trajectory.csv").exists() and _draws_the_chair(html) and "press play" in text
    assert "Computed for this user and chair" in text and "user.stature" in text


def test_liftoff_trunk_reports_the_users_effort_within_the_rate_bound(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff", "--model", "trunk", "--nodes", "40", "--hip-weight", "0.02", "--json",
                       "--out", str(tmp_path))
    payload = json.loads(out)
    assert code == 0 and payload["success"] and payload["options"]["hip_weight"] == 0.02
    bound = payload["limits"]["hip_rate_max"]
    assert bound == 250.0 and payload["peak_hip_rate"] <= bound * (1 + 1e-6)
    assert payload["J_hip"] > 0 and payload["hip_work"] > 0 and payload["hip_jump_at_liftoff"] < 1e-6
    assert {"delta_E", "motor_work", "hip_work", "backrest_work", "residual"} <= payload["energy"].keys()
    text = visible_text((tmp_path / "liftoff.html").read_text(encoding="utf-8"))
    assert "hip work" in text and "|dτ_h/dt| ≤ 250 N·m/s" in text


def test_liftoff_trunk_range_of_one_angle_is_the_rigid_liftoff(tmp_path, capsys):
    """--trunk-range 0:0 holds the trunk: the rigid body's J (seed 000 paper: 964.3 N²·s, ±0.1 %)."""
    code, out, _ = run(capsys, "liftoff", "--model", "trunk", "--trunk-range", "0:0", "--json",
                       "--out", str(tmp_path / "held"))
    held = json.loads(out)
    code_rigid, out_rigid, _ = run(capsys, "liftoff", "--json", "--out", str(tmp_path / "rigid"))
    rigid = json.loads(out_rigid)
    report("J, --trunk-range 0:0", 964.3, held["J"], "±0.1 % (and rigid J ±0.1 %)")
    assert code == code_rigid == 0 and held["model"] == "locked" and held["trunk_held_at"] == 0.0
    assert held["J"] == pytest.approx(rigid["J"], rel=1e-3) and held["J"] == pytest.approx(964.3, rel=1e-3)


def test_fitting_hip_rate_options_need_trunk_and_reach_the_limits(tmp_path, capsys):
    code, _, err = run(capsys, "fitting", "--hip-rate-max", "100", "--out", str(tmp_path / "never"))
    assert code == 2 and "need --trunk" in err and err.count("\n") == 1 and not (tmp_path / "never").exists()
    code, out, _ = run(capsys, "fitting", "--trunk", "--no-curbs", "--offsets", "0:0:1", "--hip-torques", "50:50:1",
                       "--hip-rate-max", "100", "--json", "--out", str(tmp_path / "f"))
    assert code == 0 and json.loads(out)["trunk"]["limits"]["hip_rate_max"] == 100.0


def test_liftoff_rigid_stays_todays_and_draws_the_chair(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff", "--nodes", "30", "--json", "--out", str(tmp_path))
    payload = json.loads(out)
    assert code == 0 and set(payload["params"]) == COEFFICIENTS and "peak_hip_torque" not in payload
    assert _draws_the_chair((tmp_path / "liftoff.html").read_text(encoding="utf-8"))


def _draws_the_chair(html: str) -> bool:
    """Whether one of the page's figures carries the chair's drawing (the animation's frames)."""
    return any("chair" in figure["layout"].get("meta", {}) for figure in page_figures(html))


@pytest.mark.parametrize("args, message", [
    (["--model", "trunk", "--trunk-range", "0.1:0.5"], "--trunk-range '0.1:0.5'"),
    (["--model", "trunk", "--trunk-range", "-0.2"], "--trunk-range '-0.2' is not allowed"),
    (["--model", "trunk", "--hip-torque-max", "600"], "--hip-torque-max = 600.0 is not allowed"),
    (["--hip-torque-max", "30"], "--hip-torque-max needs --model trunk"),
    (["--hip-weight", "1", "--hip-rate-max", "100"], "--hip-rate-max, --hip-weight need --model trunk"),
    (["--model", "trunk", "--hip-rate-max", "0"], "--hip-rate-max = 0.0 is not allowed"),
    (["--model", "trunk", "--hip-rate-max", "10", "--free-hip-rate"], "exclude each other"),
    (["--model", "trunk", "--hip-weight", "-1"], "--hip-weight = -1.0 is not allowed"),
    (["--model", "trunk", "--trunk-range", "2:2"], "--trunk-range '2:2'"),
    (["--model", "body"], "unknown model 'body'"),
    (["--objective", "fast"], "unknown objective 'fast'"),
])
def test_liftoff_trunk_bad_input_exits_2_with_one_line(tmp_path, capsys, args, message):
    out_dir = tmp_path / "never"
    code, out, err = run(capsys, "liftoff", *args, "--out", str(out_dir))
    assert code == 2 and message in err and err.count("\n") == 1 and not out_dir.exists()


def test_liftoff_torque_trunk_lean(tmp_path, capsys):
    code, out, _ = run(capsys, "liftoff-torque", "--trunk-lean", "-0.1745", "--json")
    lean = json.loads(out)["trunk_lean"]
    assert code == 0 and lean["tau_change"] < -10 and lean["tau_upright"] == pytest.approx(45.15, rel=1e-3)
    code, _, err = run(capsys, "liftoff-torque", "--trunk-lean", "2", "--out", str(tmp_path / "never"))
    assert code == 2 and "--trunk-lean = 2.0" in err and not (tmp_path / "never").exists()


def test_fitting_trunk_reads_the_motor_with_and_without(tmp_path, capsys):
    code, out, _ = run(capsys, "fitting", "--trunk", "--no-curbs", "--offsets", "0:0:1", "--hip-torques", "0:50:2",
                       "--json", "--out", str(tmp_path))
    payload = json.loads(out)
    rows = payload["trunk"]["rows"]
    assert code == 0 and [r["hip_torque_max"] for r in rows] == [0.0, 50.0]
    assert all(r["success"] for r in rows) and rows[1]["peak_torque"] < rows[0]["peak_rigid"]
    assert (tmp_path / "trunk_fitting.csv").exists() and (tmp_path / "trunk_fitting.html").exists()
    code, _, err = run(capsys, "fitting", "--trunk", "--hip-torques", "0:900:2", "--out", str(tmp_path / "n"))
    assert code == 2 and "--hip-torques" in err and not (tmp_path / "n").exists()


def test_the_installed_program_ends_with_the_commands_code_after_the_exit_handlers(tmp_path):
    """``run`` (the console script) skips the interpreter's teardown but not the exit handlers: a handler
    registered before it still runs, stdout is flushed, and the command's exit code is the process's."""
    import subprocess
    import sys

    marker = tmp_path / "handler-ran"
    script = ("import atexit, sys\n"
              f"atexit.register(lambda: open({str(marker)!r}, 'w').write('ran'))\n"
              "sys.argv = ['wheeliekit', *sys.argv[1:]]\n"
              "from wheeliekit.cli import run\n"
              "run()\n")
    bad = subprocess.run([sys.executable, "-c", script, "stability", "--mass", "-1"], capture_output=True,
                         text=True, cwd=tmp_path, timeout=120)
    assert bad.returncode == 2 and bad.stdout == "" and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert marker.read_text() == "ran"
    good = subprocess.run([sys.executable, "-c", script, "stability", "--json"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    assert good.returncode == 0 and '"rear_tip_deg"' in good.stdout
