"""A fast log (1 kHz) identified with a shooting node every 10 ms, and the covariance through the band
of the shooting structure: the same estimates and intervals as a state at every sample and MUMPS."""

import numpy as np
import pytest

from wheeliekit.identify import shooting
from wheeliekit.identify.log import read_log
from wheeliekit.identify.models import wheelie_model
from wheeliekit.identify.shooting import IdentifyOptions, identify
from wheeliekit.identify.synthetic import wheelie_trial

NAMES = ["reading.jc_scale", "user.offset"]


@pytest.fixture(scope="module")
def fast_log(nominal, tmp_path_factory):
    path = tmp_path_factory.mktemp("fast") / "1khz.csv"
    wheelie_trial(nominal, duration=2.0, rate=1000.0).to_csv(path, index=False)
    model = wheelie_model()
    return model, read_log(path, model.channels, model.inputs, model.alternatives)


def test_blocks_of_samples_between_nodes_change_nothing(nominal, fast_log, monkeypatch):
    """2,001 samples: 201 nodes (one per 10 ms) against 2,001 give the same estimates and standard
    errors to 1e-6 (relative), and the fitted states at every sample."""
    model, log = fast_log
    monkeypatch.setattr(shooting, "_PROBLEMS", {})  # only this test's problems in the cache
    blocked = identify(model, nominal, log, NAMES, IdentifyOptions(input_hold="foh"))
    problem = next(iter(shooting._PROBLEMS.values()))
    assert problem.nodes.size == 201
    monkeypatch.setattr(shooting, "NODE_SPACING", 0.0)
    shooting._PROBLEMS.clear()
    every = identify(model, nominal, log, NAMES, IdentifyOptions(input_hold="foh"))
    assert next(iter(shooting._PROBLEMS.values())).nodes.size == 2001
    print(f"blocked {blocked.values} ± {blocked.se}; every sample {every.values} ± {every.se}")
    assert blocked.values == pytest.approx(every.values, rel=1e-6, abs=1e-9)
    assert blocked.se == pytest.approx(every.se, rel=1e-6)
    assert np.allclose(blocked.fit["phi_fit"], every.fit["phi_fit"], atol=1e-8)


def test_the_banded_covariance_is_the_kkt_systems(nominal, fast_log, monkeypatch):
    """The θ block through the band's Schur complement against MUMPS on the whole KKT system."""
    model, log = fast_log
    banded = identify(model, nominal, log, NAMES)
    monkeypatch.setattr(shooting, "MAX_BANDWIDTH", -1)  # every system to MUMPS
    mumps = identify(model, nominal, log, NAMES)
    assert banded.se == pytest.approx(mumps.se, rel=1e-6)
    assert banded.correlation == pytest.approx(mumps.correlation, abs=1e-6)
