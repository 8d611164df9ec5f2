"""Chair measurements → parameters with standard uncertainties: each fit against known truth and
its σ against the spread of noisy repeats, and the command from template to a params file."""

import json
import math
import tomllib

import numpy as np
import pytest

from wheeliekit.cli import main
from wheeliekit.measure.chair import measure
from wheeliekit.measure.fits import fit_centre_of_mass, fit_inertia, fit_masses, period, small_angle_inertia
from wheeliekit.measure.spec import CentreOfMass, InertiaExperiment, Masses, Measurements
from wheeliekit.params import load_params
from wheeliekit.uncertainty import load_uncertainty

G = 9.81


def test_masses_are_the_readings_means():
    fit = fit_masses(Masses(with_wheels=[17.78, 17.80], without_wheels=[12.70], resolution=0.0))
    assert fit["chair.frame_mass"].value == pytest.approx(12.70)
    assert fit["chair.wheel_mass"].value == pytest.approx((17.79 - 12.70) / 2)
    assert fit["chair.wheel_mass"].sigma == pytest.approx(np.std([17.78, 17.80], ddof=1) / math.sqrt(2) / 2)


def _lines(truth, angles, rng=None, sigma=0.0):
    lines = []
    for a in angles:
        d = np.array([math.cos(a), math.sin(a)])
        pts = np.array([truth - 300 * d, truth + 250 * d])
        if rng is not None:
            pts = pts + rng.normal(0, sigma, pts.shape)
        lines.append(pts.tolist())
    return lines


def test_plumb_lines_meet_at_the_centre_and_its_sigma_matches_noisy_repeats():
    truth, angles = np.array([593.0, 473.0]), [math.pi / 2, 0.05, math.pi / 4]
    spec = dict(unit="px", scale=0.001, hip=(400.0, 300.0), y_down=True, point_sigma=2.0)
    exact = fit_centre_of_mass(CentreOfMass(lines=_lines(truth, angles), **spec))
    assert (exact.x.value, exact.y.value) == pytest.approx((0.193, -0.173), abs=1e-12)
    rng = np.random.default_rng(0)
    repeats = np.array([[f.x.value, f.y.value] for f in (
        fit_centre_of_mass(CentreOfMass(lines=_lines(truth, angles, rng, 2.0), **{**spec, "point_sigma": 2.0}))
        for _ in range(800))])
    noisy = fit_centre_of_mass(CentreOfMass(lines=_lines(truth, angles, rng, 2.0), **spec))
    # the propagated σ (the Birge ratio aside) against the spread of 800 repeats (±2.5 % one sd)
    propagated = np.sqrt(np.diag(noisy.covariance)) / noisy.birge
    assert propagated == pytest.approx(repeats.std(axis=0), rel=0.1)


def test_parallel_plumb_lines_are_refused():
    with pytest.raises(ValueError, match="parallel"):
        fit_centre_of_mass(CentreOfMass(lines=[[[0, 0], [0, 1]], [[1, 0], [1, 1]]], scale=1.0, hip=(0, 0)))


def _trials(J, masses, amplitudes, d=0.25, noise=0.0, rng=None, n=3, body=(0.0, 0.0)):
    trials = []
    Mb, db = body
    for m in masses:
        for amp in amplitudes:
            T = period(J + Mb * db ** 2 + m * d ** 2, Mb * db + m * d, math.radians(amp), G)
            periods = [T] * n if rng is None else (T + rng.normal(0, noise, n)).tolist()
            trials.append({"added_mass": m, "added_distance": d, "amplitude_deg": amp, "periods": periods})
    return trials


def test_the_finite_amplitude_fit_recovers_the_inertia_that_eq_56_overstates():
    experiment = InertiaExperiment(parameter="chair.wheel_inertia", about="pivot", period_sigma=0.001,
                                   trials=_trials(0.140, [0.930, 1.852], [15, 30, 60, 90]))
    fit = fit_inertia(experiment, G)
    assert fit.inertia.value == pytest.approx(0.140, rel=1e-6)
    # eq 56 at 90°: the period is (2/π)·K(½) = 1.18034 times the small-angle one, J_p by its square
    ratio = (2 / math.pi * 1.8540746773013719) ** 2
    J_p = 0.140 + 0.930 * 0.25 ** 2
    assert fit.small_angle[3] == pytest.approx(J_p * ratio - 0.930 * 0.25 ** 2, rel=1e-6)
    assert small_angle_inertia(fit.measured[0], 0.930, 0.25, G) == pytest.approx(fit.small_angle[0], rel=1e-12)
    # the how-to's figures: eq 56 reads J_p 0.9 % high at 15° and 39 % high at 90°
    excess = (fit.small_angle + 0.930 * 0.25 ** 2) / J_p - 1.0
    assert excess[0] == pytest.approx(0.0086, abs=0.0005) and excess[3] == pytest.approx(0.393, abs=0.001)


def test_the_inertia_sigma_matches_noisy_repeats():
    rng = np.random.default_rng(1)
    fits = [fit_inertia(InertiaExperiment(parameter="chair.frame_inertia", body_mass=12.7, body_distance=0.256,
                                          period_sigma=0.004,
                                          trials=_trials(1.67, [0.0], [5, 10, 20], noise=0.004, rng=rng,
                                                         body=(12.7, 0.256))), G)
            for _ in range(300)]
    # body alone: the trials carry the body's own mass at its distance
    values = np.array([f.inertia.value for f in fits])
    assert values.mean() == pytest.approx(1.67, rel=0.01)
    assert np.median([f.inertia.sigma for f in fits]) == pytest.approx(values.std(), rel=0.25)


def test_template_to_params_file_gives_the_seed_chair_with_uncertainties(tmp_path, capsys):
    assert main(["measure", "--template"]) == 0
    path = tmp_path / "m.toml"
    path.write_text(capsys.readouterr().out)
    chair = measure(Measurements.model_validate(tomllib.loads(path.read_text())))
    expected = {"chair.frame_mass": 12.7, "chair.wheel_mass": 2.54, "chair.frame_com_x": 0.193,
                "chair.frame_com_y": -0.173, "chair.wheel_inertia": 0.140, "chair.frame_inertia": 1.67}
    for name, value in expected.items():  # the template's readings are made from the measured Agile 2009
        e = chair.estimates[name]
        assert abs(e.value - value) <= 3 * e.sigma + 1e-3 * abs(value), name
    out = tmp_path / "out"
    assert main(["measure", str(path), "--out", str(out), "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["outputs"]
    params = load_params(files["params_toml"])
    unc = load_uncertainty(files["params_toml"], params)
    assert params.chair.wheel_inertia == pytest.approx(chair.estimates["chair.wheel_inertia"].value)
    assert set(unc.names) == set(expected) and (out / "measure.html").stat().st_size > 10_000


@pytest.mark.parametrize("text, message", [
    ("[masses]\nwith_wheels = [10.0]\nwithout_wheels = [12.0]\n", "must read more than without"),
    ("[centre_of_mass]\nscale = 0.001\nhip = [0, 0]\nlines = [[[0, 0], [0, 1]]]\n", "lines"),
    ("[[inertia]]\nparameter = \"chair.wheel_inertia\"\n[[inertia.trials]]\namplitude_deg = 10\nperiods = [1.0]\n",
     "nothing restores the swing"),
    ("[masses]\nwith_wheels = [10.0]\nwithout_wheels = [8.0]\nscale = 1\n", "scale"),
])
def test_bad_measurement_files_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, text, message):
    path = tmp_path / "m.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["measure", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and not out.exists()


def test_a_swung_frame_heavier_than_the_weighed_one_is_refused(tmp_path, capsys):
    """The template's frame swung at 12.7 kg, weighed at 10.61 kg: the frame inertia would be 1.67
    kg·m² with the first and 1.395 with the second (+20 %); refused in one line, nothing written. The
    template itself (12.70 kg weighed) passes."""
    assert main(["measure", "--template"]) == 0
    text = capsys.readouterr().out
    lighter = text.replace("without_wheels = [12.71, 12.69, 12.70]", "without_wheels = [10.61, 10.61, 10.61]")
    assert lighter != text
    path = tmp_path / "lighter.toml"
    path.write_text(lighter)
    assert main(["measure", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "weighs the frame at 10.61" in err and "(+20 %)" in err
    assert not (tmp_path / "out").exists()
