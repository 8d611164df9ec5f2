"""The appendix-C firmware in the loop (sim.firmware, sim/csrc/appendix_c.c): the transcription,
its pieces against the print, and what it does with the chair."""

import ctypes
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.sim.balance_scenarios import BalanceScenario
from wheeliekit.sim.firmware import (FIRMWARE_RADIUS, Firmware, FirmwareChain, FirmwareReading, _library,
                                     empty_chair, firmware_sources, simulate_firmware)
from wheeliekit.sim.sampled import Sample

SEED = Path("/work/shared/seeds/001_60b5c7d12ce4240a.txt")


def _tilt(theta, t_final=10.0):
    return BalanceScenario("tilt", t_final, x0=(0.0, 0.0, 0.0, theta))


def test_the_firmware_is_package_data_and_compiles_warning_free():
    from wheeliekit.sim.native import compile_check
    files = firmware_sources()
    assert set(files) == {"appendix_c.c", "appendix_c.h"} and all(t.isascii() for t in files.values())
    assert compile_check(files) == ""  # -std=c99 -Wall -Wextra -Werror -pedantic


@pytest.mark.skipif(not SEED.exists(), reason="the thesis text is not on this machine")
def test_every_cited_constant_is_on_its_thesis_line():
    """A statement citing Lnnnn with a number in it: that number is printed there (± 1 line)."""
    lines = SEED.read_text(encoding="utf-8").splitlines()
    source = firmware_sources()["appendix_c.c"]
    checked = 0
    for text in source.splitlines():
        cites = re.findall(r"L(\d{4})", text)
        code = text.split("/*")[0]
        if code.strip().startswith("*"):
            continue
        numbers = [n for n in re.findall(r"(?<![\w.])(\d+\.\d+|\d{2,})(?![\w.])", code) if n not in ("1000000",) and float(n) != 0.0]
        if not cites or not numbers:
            continue
        first = int(cites[0])
        window = "\n".join(lines[first - 2: first + 2]).replace("\\", "")
        for n in numbers:  # a decimal comma of the print (L3944's "1,9") counts as the number
            assert n in window or n.replace(".", ",") in window, (n, first, text)
            checked += 1
    print(f"{checked} constants found on their cited lines")
    assert checked >= 30


class _Bench:
    """The compiled firmware driven pass by pass with chosen inputs (no plant)."""

    def __init__(self, chain=None, comma=False):
        self.fw = Firmware(plant_params("derived"), FirmwareReading("comma" if comma else "decimal"),
                           chain or FirmwareChain())
        self.k = 0

    def step(self, pulses=(0, 0), acc=(0.0, 0.0, 16384.0), gyro=(0.0, 0.0, 0.0), truth=(0.0, 0.0, 0.0, 0.0)):
        io, fw = self.fw.io, self.fw
        io.pulses_R, io.pulses_L = pulses
        io.acc[:], io.gyro[:] = acc, gyro
        io.joy_x, io.joy_y = 512, 512
        io.millis = 100 + 20 * self.k
        io.micros = 1000 * io.millis
        io.v_R, io.v_L, io.theta, io.theta_rate = truth
        if self.k == 0:
            fw._lib.fw_setup(ctypes.byref(fw.state), ctypes.byref(fw.cfg), ctypes.byref(io))
        fw._lib.fw_loop(ctypes.byref(fw.state), ctypes.byref(io), ctypes.byref(fw.out))
        self.k += 1
        return fw.state, fw.out


def test_encoder_velocity_filter_and_ki_ramp_follow_the_print():
    b = _Bench()
    s, _ = b.step(pulses=(0, 0))
    for k in range(1, 200):
        s, _ = b.step(pulses=(13 * k, -13 * k))
        if k == 1:  # first block after it: 13 counts in 20 ms, filtered once (L3632, L3636)
            assert s.velocity_R == pytest.approx(2.30575 * 13 / 20)
            assert s.velocity_R_filt == pytest.approx(0.1318 * 2.30575 * 13 / 20)
        assert s.KI == min(k + 1, 150)  # L3664–3668
    v = 2.30575 * 13 / 20
    assert s.velocity_R_filt == pytest.approx(v, rel=1e-9) and s.velocity_L_filt == pytest.approx(-v, rel=1e-9)
    assert s.vel_Ang == pytest.approx(2 * v / 0.6, rel=1e-9)  # L3652
    assert _Bench(FirmwareChain(ki_ramp=False)).step()[0].KI == 150


@pytest.mark.parametrize("comma", [False, True])
def test_the_freerun_law_as_each_reading_parses_it(comma):
    """Exact inputs (the ablation channels): Output_P_R and Output_I_R of L3944–3950 by hand."""
    b = _Bench(FirmwareChain.ideal(), comma=comma)
    I0 = b.step()[0].Output_I_R
    theta, rate, vR, vL = 0.03, -0.2, 0.4, 0.1
    s, out = b.step(truth=(vR, vL, theta, rate))
    w = (vR - vL) / 0.6  # L3652, no filter in the ideal chain
    err_th, err_w = s.Ref_Ang - theta, s.Ref_velAng_joy - w  # L3939–3940
    assert s.timeChange == 20 and s.KI == 150 and s.vel_Ang == pytest.approx(w)
    if comma:
        P = 9 * rate - 34.33 * err_th
        I = I0 + 347 * err_th / 20
    else:
        P = 4.097 * w - 1.9 * rate - 34.33 * err_th
        I = I0 + (150 * -23.638 * err_w + 150 * 20.347 * err_th) / 20
    assert s.Output_P_R == pytest.approx(P, rel=1e-12)
    assert s.Output_I_R == pytest.approx(I, rel=1e-12)
    R = float(np.float32(min(max(-P + I, -25.0), 25.0) * 255 / 25))  # map_double returns a float
    assert s.Output_R == pytest.approx(R, rel=1e-7)
    assert out.duty_R == int(abs(s.Output_R)) and out.dir_R == (1 if s.Output_R >= 0 else -1)


def test_the_kalman_filter_finds_the_angle_and_the_gyro_bias():
    """Accelerometer at 5°, gyro reading a constant 2 °/s while still: angle → 5°, bias → 2 °/s."""
    b = _Bench()
    a = math.radians(5.0)
    acc = (-16384 * math.sin(a), 0.0, 16384 * math.cos(a))
    for _ in range(1500):  # 30 s
        s, _ = b.step(acc=acc, gyro=(0.0, 2.0 * 131.0, 0.0))
    print(f"angle {s.kalAngleY:.4f}° (5), bias {s.kalmanY.bias:.4f} °/s (2)")
    assert s.kalAngleY == pytest.approx(5.0, abs=0.02)
    assert s.kalmanY.bias == pytest.approx(2.0, abs=0.02)
    assert s.kalAngleY_rad == pytest.approx(s.kalAngleY * 0.01745329252)


def test_the_state_layout_matches_the_header():
    assert _library().fw_state_size() == ctypes.sizeof(Firmware(plant_params("derived")).state)


def test_the_firmware_runs_a_design_as_the_python_law_does():
    """Every element ideal, no ramp: the firmware's voltages are the sampled PI's × 24/25 (its ±25 V
    mapped onto a 24 V bridge) with ω read through L3632's radius, on the same samples."""
    from wheeliekit.sim.sil import PythonLaw
    from wheeliekit.sim.sampled import run_sampled
    params = plant_params("derived")
    law = design_balance("pi", "freerun", "derived", 0.02)
    fw = Firmware(params, FirmwareReading(), FirmwareChain.ideal(), design=law)
    shadow, worst = PythonLaw(law), [0.0]

    def step(sample: Sample):
        u = fw(sample)
        x = sample.x.copy()
        x[1] *= FIRMWARE_RADIUS / params.r
        u_py = shadow(Sample(sample.k, sample.t, x, sample.wheels, sample.xdot, sample.references))
        worst[0] = max(worst[0], float(np.max(np.abs(u - 0.96 * u_py))))
        return u

    run = run_sampled(params, _tilt(0.01, 4.0), 0.02, step, {"kind": "check", "mode": "freerun"})
    print(f"max |u_firmware − 0.96·u_python| = {worst[0]:.2e} V (tolerance 1e-6 V: map_double "
          "returns a float, L3352)")
    assert run.max_abs_voltage < 24.0 and worst[0] < 1e-6


def test_the_printed_firmware_does_not_hold_the_empty_chair():
    """The finding (README): as printed, under either reading and wiring, the firmware falls."""
    for plant in ("derived", "derived-fit"):
        chair = empty_chair(plant_params(plant))
        for constants in ("decimal", "comma"):
            for wiring in (-1.0, 1.0):
                r = simulate_firmware(chair, _tilt(0.02), FirmwareReading(constants, wiring))
                print(plant, constants, wiring, r.run.reason)
                assert not r.run.stable


def test_the_printed_law_is_unstable_by_hand_too():
    """Independent of the C code: the printed law (ideal chain, KI = 150) on the ZOH model of the
    empty chair, linearised by hand from L3944–3962, has |z| > 1 for both wirings."""
    from wheeliekit.robustness.firmware_limits import printed_law_radius
    for plant in ("derived", "derived-fit"):
        for wiring in (-1.0, 1.0):
            radius = printed_law_radius(empty_chair(plant_params(plant)), wiring)
            print(plant, wiring, f"spectral radius {radius:.3f}")
            assert radius > 1.1
    # the print restored to eq 7.1–7.2's law (signs, Ts·Ki) is the sampled design's loop
    from wheeliekit.robustness.discrete_lyapunov import sampled_closed_loop
    from wheeliekit.robustness.firmware_limits import eq_7_design_on
    chair = empty_chair(plant_params("derived-fit"))
    restored = printed_law_radius(chair, 1.0, tilt_sign=-1.0, integral_sign=-1.0, integral_scale=1 / 375)
    design = np.abs(np.linalg.eigvals(sampled_closed_loop(eq_7_design_on(chair), chair))).max()
    print(f"restored print {restored:.4f}, eq 7.1–7.2 sampled {design:.4f}")
    assert restored == pytest.approx(design, abs=0.01) and design > 1.0


def test_the_missing_ts_on_the_integral_not_the_signs_makes_the_printed_law_unstable():
    """Ranked causes (README): on the empty derived / derived-fit chairs (wiring −1) dividing the
    print's integral increments by 375 (Ts·Ki) alone gives |z| = 1.038 / 1.056, within 0.025 of the
    design's own 1.030 / 1.036; the design's signs with the ×375 integral kept stay at
    1.169 / 12.71; both restored 1.032 / 1.039. Tolerance 0.002 on each stated |z|."""
    from wheeliekit.robustness.discrete_lyapunov import sampled_closed_loop
    from wheeliekit.robustness.firmware_limits import eq_7_design_on, printed_law_radius
    expected = {"derived": (1.038, 1.169, 1.032, 1.030), "derived-fit": (1.056, 12.71, 1.039, 1.036)}
    for plant, (ts_ki, signs, both, design) in expected.items():
        chair = empty_chair(plant_params(plant))
        ours_ts_ki = printed_law_radius(chair, -1.0, integral_scale=1 / 375)
        ours_signs = printed_law_radius(chair, 1.0, tilt_sign=-1.0, integral_sign=-1.0)
        ours_both = printed_law_radius(chair, 1.0, tilt_sign=-1.0, integral_sign=-1.0, integral_scale=1 / 375)
        ours_design = np.abs(np.linalg.eigvals(sampled_closed_loop(eq_7_design_on(chair), chair))).max()
        print(f"{plant}: Ts·Ki alone expected {ts_ki}, ours {ours_ts_ki:.4f}; signs alone expected {signs}, "
              f"ours {ours_signs:.4f}; both expected {both}, ours {ours_both:.4f}; design expected {design}, "
              f"ours {ours_design:.4f} (tolerance 0.002; 0.01 on 12.71)")
        assert ours_ts_ki == pytest.approx(ts_ki, abs=0.002)
        assert ours_signs == pytest.approx(signs, abs=0.01 if signs > 10 else 0.002)
        assert ours_both == pytest.approx(both, abs=0.002)
        assert ours_design == pytest.approx(design, abs=0.002)
        assert ours_ts_ki - ours_design < 0.025 < ours_signs - ours_design


def test_eq_5_5s_integral_sign_leaves_the_printed_gains_further_from_stable():
    """u = −K·x + k_I·ξ (eq 5.5 as printed, the firmware's sign) against u = −K·x − Ki·ξ (the
    design's): expected |z| = 1.048 / 1.060 against 1.030 / 1.036 (derived / derived-fit, empty),
    tolerance 0.002."""
    from wheeliekit.control.design import LinearController
    from wheeliekit.robustness.discrete_lyapunov import sampled_closed_loop
    from wheeliekit.robustness.firmware_limits import eq_7_design_on
    for plant, (printed_sign, design_sign) in {"derived": (1.048, 1.030), "derived-fit": (1.060, 1.036)}.items():
        chair = empty_chair(plant_params(plant))
        law = eq_7_design_on(chair)
        flipped = LinearController(law.kind, law.mode, law.K, -law.Ki, law.poles, law.Ts, meta=law.meta)
        radius = [np.abs(np.linalg.eigvals(sampled_closed_loop(c, chair))).max() for c in (flipped, law)]
        print(f"{plant}: eq 5.5's sign expected {printed_sign}, ours {radius[0]:.4f}; the design's expected "
              f"{design_sign}, ours {radius[1]:.4f}")
        assert radius == pytest.approx([printed_sign, design_sign], abs=0.002)
        assert radius[0] > radius[1]


def _integrals_after(pass_ms, design=None, theta=0.01, seconds=1.0):
    """(ξ_θ3, Output_I_L) after ``seconds`` of passes at a constant tilt, every element ideal."""
    fw = Firmware(plant_params("derived"), FirmwareReading(pass_ms=pass_ms), FirmwareChain.ideal(), design=design)
    for k in range(int(round(seconds * 1000 / pass_ms)) + 1):
        fw(Sample(k, k * pass_ms / 1000, np.array([0.0, 0.0, 0.0, theta]), np.array([theta, theta]), np.zeros(4),
                  {"v_ref": 0.0, "omega_ref": 0.0}))
    return fw.state.xi[1], fw.state.Output_I_L


@pytest.mark.parametrize("pass_ms", [10, 5, 1])
def test_passes_shorter_than_20_ms_over_integrate(pass_ms):
    """Both laws integrate per pass: the design law adds Ts·e with Ts = 20 ms on every pass, so
    20/pass_ms times the 20 ms passes' integral (to 2 %); the printed law adds KI·k·e/timeChange,
    expected 3.0 / 8.3 / 72× at 10 / 5 / 1 ms (Σ 20/timeChange over a block; to 2 %)."""
    law = design_balance("pi", "freerun", "derived", 0.02)
    base_xi, base_I = _integrals_after(20, law)[0], _integrals_after(20)[1]
    xi, out_I = _integrals_after(pass_ms, law)[0], _integrals_after(pass_ms)[1]
    printed_ratio = 1 + sum(20 / (j * pass_ms) for j in range(1, 20 // pass_ms))
    print(f"pass {pass_ms} ms: design law ×{xi / base_xi:.3f} (expected {20 / pass_ms:g}), printed law "
          f"×{out_I / base_I:.3f} (expected {printed_ratio:.2f})")
    assert xi / base_xi == pytest.approx(20 / pass_ms, rel=0.02)
    assert out_I / base_I == pytest.approx(printed_ratio, rel=0.02)
    assert printed_ratio == pytest.approx({10: 3.0, 5: 8.33, 1: 71.95}[pass_ms], abs=0.01)


def test_a_design_through_the_whole_chain_holds_the_loaded_chair():
    params = plant_params("derived")
    law = design_balance("pi", "freerun", "derived", 0.02)
    r = simulate_firmware(params, _tilt(0.05), design=law)
    print(r.run.reason, r.run.max_abs_theta3)
    assert r.run.stable and r.pwm.shape[1] == 5
    assert set(np.unique(np.abs(r.pwm[:, 3]))) <= set(range(256))  # 8-bit duties


def test_cli_and_sweep_run_the_firmware(tmp_path, capsys):
    from wheeliekit.cli import main
    code = main(["simulate", "balance", "--firmware", "appendix-c", "--mode", "freerun", "--empty-chair",
                 "--plant", "derived-fit", "--out", str(tmp_path / "fw"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["stable"] is False and out["reading"]["constants"] == "decimal"
    assert (tmp_path / "fw" / "balance.csv").exists()
    assert main(["simulate", "balance", "--firmware", "appendix-c", "--mode", "indoor",
                 "--out", str(tmp_path / "x")]) == 2
    assert "freerun" in capsys.readouterr().err
    spec = tmp_path / "fw.toml"
    spec.write_text('[study]\nname = "fw"\nplant = "balance"\ntask = "scenario"\ncontrollers = ["pi"]\n'
                    'modes = ["freerun"]\nmodel = "derived"\ndiscrete = 0.02\nfirmware = "appendix-c"\n'
                    'firmware_law = "design"\nfirmware_ideal = ["kalman"]\nscenario = "initial-tilt"\n'
                    'metrics = ["stable", "reason"]\n[[axes]]\nname = "l3"\nvalues = [0.2]\n')
    assert main(["sweep", "run", str(spec), "--out", str(tmp_path / "s"), "--workers", "1"]) == 0
    import pandas as pd
    rows = pd.read_csv(tmp_path / "s" / "results.csv")
    assert list(rows["status"]) == ["done"] and bool(rows["stable"].iloc[0])
    bad = tmp_path / "bad.toml"
    bad.write_text(spec.read_text().replace('firmware_ideal = ["kalman"]', 'firmware_ideal = ["radar"]'))
    assert main(["sweep", "run", str(bad), "--out", str(tmp_path / "b")]) == 2
    assert "radar" in capsys.readouterr().err
