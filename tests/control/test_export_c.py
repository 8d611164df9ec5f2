"""Generated C for every law × mode (control.export_c): dependency-free C99, warning-free for a PC
and a freestanding single-precision build, and equal to its Python law in the loop (≤ 1e-9 V)."""

import json
import re

import numpy as np
import pytest

from wheeliekit.control.balance_designs import CONTROLLERS, design_balance, plant_params
from wheeliekit.control.export_c import c_controller
from wheeliekit.control.modes import MODES
from wheeliekit.sim.balance_scenarios import BalanceScenario, Profile, Ramp
from wheeliekit.sim.sil import build_checks, sil_check

ALLOWED_INCLUDES = {"stdint.h", "math.h", "stddef.h"}
SIL_TOL = 1e-9  # V


def _scenario():
    """Saturating tilt, a leaning user, and speed and turning references (6 s)."""
    return BalanceScenario("sil", 6.0, x0=(0.0, 0.0, 0.0, 0.12), lean=Profile((Ramp(1.0, 2.0, 0.05),)),
                           v_ref=Profile((Ramp(1.0, 3.0, 0.3),)), omega_ref=Profile((Ramp(2.0, 4.0, 0.2),)))


class _Laws(dict):
    """Designed on first use, so one failing design fails only its own cases."""

    def __missing__(self, key):
        self[key] = design_balance(key[0], key[1], "derived", 0.02)
        return self[key]


@pytest.fixture(scope="module")
def laws():
    return _Laws()


@pytest.mark.parametrize("mode", list(MODES))
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_law_compiles_clean_and_matches_python_in_the_loop(laws, controller, mode):
    law = laws[(controller, mode)]
    code = c_controller(law)
    for name, text in code.files.items():
        assert text.isascii()
        for word in ("malloc", "calloc", "realloc", "free(", "printf"):
            assert word not in text, (name, word)
        system = set(re.findall(r"#include\s*<([^>]+)>", text))
        local = set(re.findall(r'#include\s*"([^"]+)"', text))
        assert system <= ALLOWED_INCLUDES and local <= {f"{code.prefix}.h"}, (system, local)
    build = build_checks(code)  # raises on any warning (-Werror), PC and freestanding float builds
    assert build["undefined_symbols"] == []  # no libc, no libm: links on bare metal
    result = sil_check(law, plant_params("derived"), _scenario(), code)
    u = result.trace[["u_c_1", "u_c_2"]].to_numpy()
    print(f"{controller}/{mode}: SIL max |u_C − u_Python| = {result.max_abs_diff:.2e} V (tolerance "
          f"{SIL_TOL:g}); max |u| {np.abs(u).max():.2f} V over {len(u)} samples")
    assert len(result.trace) == 300
    assert result.max_abs_diff <= SIL_TOL


def test_the_check_sees_a_wrong_gain(laws):
    """A C law one digit off in one gain fails the comparison (the check is not vacuous)."""
    law = laws[("lqr", "joystick")]
    code = c_controller(law)
    source = code.files[f"{code.prefix}.c"]
    k = f"{float(law.K[0, 3]):.17g}"
    assert k in source
    wrong = source.replace(k, f"{float(law.K[0, 3]) * 1.001:.17g}", 1)
    from dataclasses import replace
    bad = replace(code, files={**code.files, f"{code.prefix}.c": wrong})
    result = sil_check(law, plant_params("derived"), _scenario(), bad)
    print(f"a 0.1 % error in K[0, θ3]: SIL max difference {result.max_abs_diff:.3g} V")
    assert result.max_abs_diff > 1e-3


def test_a_continuous_law_is_refused_and_prefixes_are_c_identifiers():
    with pytest.raises(ValueError, match="sampling period"):
        c_controller(design_balance("lqr", "indoor", "derived"))
    with pytest.raises(ValueError, match="C identifier"):
        c_controller(design_balance("lqr", "indoor", "derived", 0.02), prefix="bad-name")


def test_export_controller_command_writes_and_checks(tmp_path, capsys):
    from wheeliekit.cli import main
    code = main(["export-controller", "--controller", "dsmc", "--mode", "joystick", "--discrete", "0.02",
                 "--out", str(tmp_path), "--check", "--scenario", "initial-tilt", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {"files", "sil_max_abs_diff"} <= set(out)
    assert out["sil_max_abs_diff"] <= SIL_TOL and out["build"]["undefined_symbols"] == []
    names = {p.split("/")[-1] for p in out["files"]}
    assert {"wk_dsmc_joystick.h", "wk_dsmc_joystick.c", "sil.csv"} <= names
    assert all((tmp_path / n).exists() for n in names)
    code = main(["export-controller", "--controller", "lqr", "--prefix", "9x", "--out", str(tmp_path)])
    assert code == 2 and "C identifier" in capsys.readouterr().err
