"""The fitting table leaves the lift-off OCP unsolved where τ_nf is above the motor limit (the row
fails torque_ok whatever the OCP says) and solves it everywhere else."""

import numpy as np

from wheeliekit.models import compose
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.robustness.fitting import fitting_table


def test_the_ocp_is_asked_only_where_the_liftoff_torque_is_within_the_motor(nominal):
    offsets = [0.0, 0.03, 0.05, 0.08]
    frame = fitting_table(nominal, [(1.75, 75.0)], 60.0, 0.05, offsets).frame
    above = frame["tau_liftoff"] > 60.0
    assert list(above) == [False, False, True, True]
    assert frame.loc[above, "ocp_feasible"].isna().all() and frame.loc[above, "J"].isna().all()
    assert not frame.loc[above, "ok"].any()
    solved = frame.loc[~above]
    assert solved["ocp_feasible"].all() and np.isfinite(solved["J"]).all()
    expected = LiftoffProblem(LiftoffOptions(torque_max=60.0)).solve(compose(nominal.replace(**{"user.offset": 0.03})))
    assert abs(solved["J"].iloc[1] - expected.J) <= 1e-6 * expected.J
    assert list(frame["ok"]) == list(frame["torque_ok"] & frame["margin_ok"] & frame["ocp_feasible"].fillna(False))
