"""Every page that shows an outcome computed with the parameters' uncertainty shows its ± and 95 %
interval: the lift-off's and the lift-off torque map's."""

import json
import re

from wheeliekit.cli import main


def _text(path):
    return re.sub(r"<[^>]+>", " ", path.read_text())


def test_the_liftoff_and_torque_pages_show_the_spread(tmp_path, capsys):
    unc = tmp_path / "unc.toml"
    unc.write_text('[uncertainty]\n"user.mass" = 3.0\n"user.offset" = 0.01\n')
    assert main(["liftoff", "--uncertainty", str(unc), "--out", str(tmp_path / "lo"), "--json"]) == 0
    spread = json.loads(capsys.readouterr().out)["uncertainty"]
    page = _text(tmp_path / "lo" / "liftoff.html")
    assert "With the parameters" in page and "user.offset = 0 ± 0.01" in page
    j = f"{spread['J']['value']:.4g} ± {spread['J']['sd']:.2g}"
    assert spread["J"]["sd"] > 0 and f"J = {j} N²·s" in page and j in page
    assert main(["liftoff", "--out", str(tmp_path / "plain"), "--json"]) == 0
    assert "With the parameters" not in _text(tmp_path / "plain" / "liftoff.html")
    capsys.readouterr()
    assert main(["liftoff-torque", "--map", "--uncertainty", str(unc), "--out", str(tmp_path / "map"), "--json"]) == 0
    spread = json.loads(capsys.readouterr().out)["uncertainty"]
    page = _text(tmp_path / "map" / "liftoff_torque_map.html")
    assert f"{spread['tau_liftoff']['value']:.4g} ± {spread['tau_liftoff']['sd']:.2g}" in page
