import pytest

from wheeliekit.errors import ConfigError, ParameterError, UnknownNameError
from wheeliekit.params import describe_preset, load_params, preset


def test_nominal_preset_cites_every_value():
    table = describe_preset("agile2009-nominal")
    assert (table["source"].str.len() > 0).all(), table[table["source"] == ""]
    assert "calibrated" in table.set_index("name").loc["reading.jc_scale", "source"]


def test_bmi_default_mass():
    p = preset().replace(**{"user.mass": None, "user.stature": 1.80})
    assert p.user.body_mass == pytest.approx(25 * 1.80 ** 2)


@pytest.mark.parametrize("field, value, needle", [
    ("user.mass", -3.0, "user.mass = -3.0 is not allowed; expected a number in [30.0, 200.0] kg"),
    ("user.stature", 2.5, "user.stature = 2.5"),
    ("chair.wheel_radius", 0.0, "chair.wheel_radius"),
    ("reading.wheel_mass_count", 3, "1 or 2"),
])
def test_out_of_range_values_are_refused_naming_field_value_and_range(field, value, needle):
    with pytest.raises(ParameterError) as err:
        preset().replace(**{field: value})
    assert needle in str(err.value)


def test_toml_file_over_preset(tmp_path):
    f = tmp_path / "me.toml"
    f.write_text('preset = "agile2009-literal"\n[user]\nstature = 1.82\nmass = 80\n'
                 '[chair]\nframe_mass = 11.0\n')
    p = load_params(f)
    assert (p.user.stature, p.user.mass, p.chair.frame_mass, p.reading.jc_scale) == (1.82, 80, 11.0, 1.0)
    assert p.name == "me"


@pytest.mark.parametrize("text, error, needle", [
    ("[user]\nmass = 500\n", ParameterError, "user.mass = 500"),
    ("[user]\nweight = 80\n", ParameterError, "user.weight"),
    ("[user\nmass = 80\n", ConfigError, "line 1"),
    ('preset = "nope"\n', UnknownNameError, "unknown preset 'nope'"),
])
def test_bad_toml_names_file_and_problem(tmp_path, text, error, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(error) as err:
        load_params(f)
    assert needle in str(err.value)
    if error is not UnknownNameError:
        assert str(f) in str(err.value)


@pytest.mark.parametrize("changes, message", [
    ({"user.mas": 82}, "user.mas is not a parameter; user has: stature, mass, bmi, offset"),
    ({"usr.mass": 82}, "usr.mass is not a parameter; WheelieParams has: name, user, chair, reading, g, slope"),
    ({"gravity": 9.8}, "gravity is not a parameter; WheelieParams has: name, user, chair, reading, g, slope"),
])
def test_an_unknown_key_is_named_as_no_parameter_with_the_known_keys(changes, message):
    with pytest.raises(ParameterError) as err:
        preset().replace(**changes)
    assert str(err.value) == message


def test_an_unknown_key_in_a_file_names_the_file_and_the_known_keys(tmp_path):
    from wheeliekit.params.balance import BalanceParams
    from wheeliekit.params.validation import validated

    path = tmp_path / "mine.toml"
    path.write_text("[user]\nmas = 82.0\n")
    with pytest.raises(ParameterError, match=r"mine\.toml: user\.mas is not a parameter; user has: stature, mass"):
        load_params(path)
    with pytest.raises(ParameterError, match=r"^m5 is not a parameter; BalanceParams has: name, m1, m2, m3, m4"):
        validated(BalanceParams, {"m5": 3.0})
