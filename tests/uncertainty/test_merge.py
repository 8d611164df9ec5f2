"""--uncertainty adds to a --params file's own [uncertainty] table: a measured chair keeps its σ when
the user's offset error is added, and a name in both takes the added file's σ."""

import json

import pytest

from wheeliekit.cli import main


def test_the_uncertainty_file_adds_to_the_params_files_table(tmp_path, capsys):
    params = tmp_path / "chair.toml"
    params.write_text('preset = "agile2009-nominal"\n[chair]\nframe_inertia = 1.7\n[uncertainty]\n'
                      '"chair.frame_inertia" = 0.1\n"chair.frame_mass" = 0.2\n[correlation]\n'
                      '"chair.frame_inertia, chair.frame_mass" = 0.5\n')
    extra = tmp_path / "user.toml"
    extra.write_text('[uncertainty]\n"user.offset" = 0.01\n"chair.frame_mass" = 0.4\n')

    def sd(*args):
        assert main(["liftoff-torque", "--params", str(params), *args, "--json"]) == 0
        return json.loads(capsys.readouterr().out)
    own, both = sd(), sd("--uncertainty", str(extra))
    assert set(both["uncertainty"]["parameters"]) == {"chair.frame_inertia", "chair.frame_mass", "user.offset"}
    assert both["uncertainty"]["parameters"]["chair.frame_mass"]["sigma"] == pytest.approx(0.4)
    assert both["uncertainty"]["parameters"]["chair.frame_inertia"]["sigma"] == pytest.approx(0.1)
    assert both["uncertainty"]["tau_liftoff"]["sd"] > own["uncertainty"]["tau_liftoff"]["sd"]  # the offset adds
