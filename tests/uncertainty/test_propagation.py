"""Uncertainty carried to outcomes: the lift-off NLP's sensitivity against re-solving, first-order
standard deviations and fitting probabilities against sampling, and the uncertainty file's errors."""

import numpy as np
import pytest

from wheeliekit.errors import ConfigError, ParameterError
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.params import load_params
from wheeliekit.robustness.fitting import fitting_table
from wheeliekit.uncertainty import load_uncertainty, uncertainty_from_tables
from wheeliekit.uncertainty.outcomes import (fitting_outcome, fitting_probabilities, liftoff_torque_uncertainty,
                                             liftoff_uncertainty, torque_outcome)
from wheeliekit.uncertainty.propagate import draws, sample, with_values

OFFSET_AND_INERTIA = {"uncertainty": {"user.offset": 0.01, "chair.frame_inertia": "10%"}}


@pytest.fixture(scope="module")
def unc(nominal):
    return uncertainty_from_tables(nominal, OFFSET_AND_INERTIA, "test")


@pytest.mark.parametrize("torque_max", [None, 80.0])
def test_nlp_sensitivity_equals_central_differences_of_re_solves(nominal, unc, torque_max):
    problem = LiftoffProblem(LiftoffOptions(torque_max=torque_max))
    result = problem.solve(nominal)
    spread = liftoff_uncertainty(problem, nominal, result, unc)
    grads = []
    for name, value in zip(unc.names, unc.nominal):
        h = 1e-4 * max(abs(value), 1.0)
        plus = problem.solve(with_values(nominal, [name], [value + h]), warm_start=result)
        minus = problem.solve(with_values(nominal, [name], [value - h]), warm_start=result)
        grads.append([(plus.J - minus.J) / (2 * h), (plus.peak_torque - minus.peak_torque) / (2 * h)])
    grads = np.array(grads)
    sd = np.sqrt(np.einsum("ik,ij,jk->k", grads, unc.covariance, grads))
    assert spread["J"]["sd"] == pytest.approx(sd[0], rel=1e-5)
    assert spread["peak_torque"]["sd"] == pytest.approx(sd[1], rel=1e-5, abs=1e-9)
    if torque_max is not None:  # the peak torque sits on the bound: it cannot move
        assert result.peak_torque == pytest.approx(torque_max) and spread["peak_torque"]["sd"] == 0.0
    assert spread["t_final"]["sd"] == 0.0  # tf sits on tf_max


def test_first_order_sd_of_the_liftoff_torque_matches_sampling(nominal, unc):
    first = liftoff_torque_uncertainty(nominal, unc)["tau_liftoff"]
    drawn = sample(torque_outcome, nominal, unc, 3000, seed=1)["tau_liftoff"]
    # ±1 cm offset moves τ_nf by about ±4 N·m (eq 62 is nearly linear in both parameters)
    assert first["sd"] == pytest.approx(4.23, abs=0.01)
    assert first["sd"] == pytest.approx(drawn.std(), rel=0.05)
    assert first["value"] == pytest.approx(drawn.mean(), abs=3 * drawn.std() / np.sqrt(3000))


def test_first_order_sd_of_the_effort_matches_sampling(nominal, unc):
    problem = LiftoffProblem(LiftoffOptions())
    result = problem.solve(nominal)
    first = liftoff_uncertainty(problem, nominal, result, unc)["J"]
    J = [problem.solve(with_values(nominal, unc.names, x), warm_start=result).J for x in draws(unc, 150, seed=2)]
    # 150 draws estimate a standard deviation to about ±6 % (one sd); J is curved in the offset
    assert first["sd"] == pytest.approx(np.std(J, ddof=1), rel=0.2)


def test_fitting_probabilities_agree_with_sampling_within_two_points(nominal, unc):
    offsets = [-0.05, 0.03, 0.04]
    table = fitting_table(nominal, [(1.75, None)], 60.0, 0.05, offsets)
    frame = fitting_probabilities(table, nominal, unc)
    checked = 0
    for row in frame.itertuples(index=False):
        params = nominal.replace(**{"user.stature": row.stature, "user.mass": row.mass, "user.offset": row.offset})
        drawn = sample(fitting_outcome, params, unc.at(params), 6000, seed=3)
        for p, sampled in ((row.p_torque_ok, (drawn["tau_liftoff"] <= 60.0).mean()),
                           (row.p_margin_ok, (drawn["margin"] >= 0.05).mean())):
            assert abs(p - sampled) <= 0.02, (row.offset, p, sampled)
            checked += 0.02 < p < 0.98
    assert checked >= 3  # the rows were chosen where the verdict is uncertain


def test_a_params_file_carries_its_uncertainty(tmp_path, nominal):
    path = tmp_path / "chair.toml"
    path.write_text('[user]\noffset = 0.02\n[uncertainty]\n"user.offset" = 0.01\n"chair.wheel_inertia" = 0.005\n'
                    '[correlation]\n"user.offset, chair.wheel_inertia" = 0.5\n')
    params = load_params(path)
    unc = load_uncertainty(path, params)
    assert params.user.offset == 0.02 and unc.names == ("user.offset", "chair.wheel_inertia")
    assert unc.covariance[0, 1] == pytest.approx(0.5 * 0.01 * 0.005)


@pytest.mark.parametrize("tables, message", [
    ({"uncertainty": {"user.ofset": 0.01}}, "user.ofset is not a parameter; known here: stature, mass, bmi, offset"),
    ({"uncertainty": {"user.offset": -1}}, "expected a standard deviation ≥ 0"),
    ({"uncertainty": {"user.offset": "ten%"}}, "expected a percentage"),
    ({"uncertainty": {"chair.name": 1}}, "is not a number"),
    ({"uncertainty": {"user.offset": 0.01}, "correlation": {"user.offset, user.mass": 0.2}}, "two different names"),
    ({"uncertainty": {"user.offset": 0.01, "user.stature": 0.01}, "correlation": {"user.offset, user.stature": 2}},
     "expected a number in [-1, 1]"),
])
def test_bad_uncertainty_tables_name_the_problem(nominal, tables, message):
    with pytest.raises((ConfigError, ParameterError), match=None) as info:
        uncertainty_from_tables(nominal, tables, "u.toml")
    assert message in str(info.value)


def test_fitting_and_liftoff_commands_carry_the_uncertainty(tmp_path, capsys):
    import json

    import pandas as pd

    from wheeliekit.cli import main

    spec = tmp_path / "u.toml"
    spec.write_text('[uncertainty]\n"user.offset" = 0.01\n"chair.frame_inertia" = "10%"\n')
    out = tmp_path / "fit"
    assert main(["fitting", "--uncertainty", str(spec), "--offsets", "0.02:0.05:4", "--out", str(out)]) == 0
    frame = pd.read_csv(out / "fitting.csv")
    assert {"tau_liftoff_sd", "p_torque_ok", "p_margin_ok"} <= set(frame.columns)
    assert frame["p_torque_ok"].between(0, 1).all() and frame["p_torque_ok"].is_monotonic_decreasing
    capsys.readouterr()
    assert main(["liftoff", "--uncertainty", str(spec), "--json"]) == 0
    spread = json.loads(capsys.readouterr().out)["uncertainty"]
    assert spread["J"]["sd"] > 0 and spread["tau_liftoff"]["sd"] == pytest.approx(4.23, abs=0.01)


@pytest.mark.parametrize("text, message", [
    ('[uncertainty]\n"user.ofset" = 0.01\n', "user.ofset is not a parameter"),
    ("[other]\nx = 1\n", "no [uncertainty] table"),
])
def test_a_bad_uncertainty_file_exits_2_and_writes_nothing(tmp_path, capsys, text, message):
    from wheeliekit.cli import main

    spec = tmp_path / "u.toml"
    spec.write_text(text)
    out = tmp_path / "fit"
    assert main(["fitting", "--uncertainty", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and not out.exists()


@pytest.mark.parametrize("table, J_sd, peak_sd, tau_sd", [
    ({"user.offset": 0.01, "chair.frame_inertia": "10%"}, 182.6, 8.61, 4.23),
    ({"user.offset": 0.01}, 182.5, 8.61, 4.23),
    ({"chair.frame_inertia": "10%"}, 6.9, 0.04, 0.00),
    ({"chair.wheel_inertia": "10%"}, 2.2, 0.08, 0.07),
    ({"reading.jc_scale": "10%"}, 48.9, 0.30, 0.00),
])
def test_the_documented_spreads_of_the_nominal_chair(nominal, table, J_sd, peak_sd, tau_sd):
    """The table of docs/explanations/uncertainty.md (and the closing numbers): J = 964.3 N²·s,
    τ_nf = 45.15 N·m, with their first-order standard deviations, to the digits printed there."""
    problem = LiftoffProblem(LiftoffOptions())
    result = problem.solve(nominal)
    unc = uncertainty_from_tables(nominal, {"uncertainty": table}, "docs")
    spread = liftoff_uncertainty(problem, nominal, result, unc)
    tau = liftoff_torque_uncertainty(nominal, unc)["tau_liftoff"]
    assert spread["J"]["value"] == pytest.approx(964.3, abs=0.05) and tau["value"] == pytest.approx(45.15, abs=0.005)
    assert spread["J"]["sd"] == pytest.approx(J_sd, abs=0.05)
    assert spread["peak_torque"]["sd"] == pytest.approx(peak_sd, abs=0.005)
    assert tau["sd"] == pytest.approx(tau_sd, abs=0.005)


@pytest.mark.parametrize("name", ["chair.frame_mass", "chair.wheel_mass"])
def test_a_load_cell_error_of_50_g_moves_the_liftoff_torque_by_less_than_a_tenth(nominal, name):
    """docs/how-to/measuring-your-chair.md: ±0.05 kg changes τ_nf by < 0.1 N·m (0.057 and 0.048)."""
    unc = uncertainty_from_tables(nominal, {"uncertainty": {name: 0.05}}, "docs")
    assert 0.0 < liftoff_torque_uncertainty(nominal, unc)["tau_liftoff"]["sd"] < 0.1
