"""The fitting table with curbs, its users shared among processes, gives the rows one process gives,
and its curb limits equal the bisections' (the frontier search's reference)."""

import pandas as pd

from wheeliekit.robustness.fitting import fitting_table

USERS = [(1.55, 50.0), (1.75, 110.0, "heavy")]
OFFSETS = [0.0, 0.04]
COLUMNS = ["user", "offset", "tau_liftoff", "J", "casters_over_m", "max_curb_m", "max_ramp_deg", "ok"]


def test_two_workers_give_the_rows_of_one_and_the_bisections_limits(nominal):
    pooled = fitting_table(nominal, USERS, 60.0, 0.05, OFFSETS, min_curb=0.05, workers=2).frame
    serial = fitting_table(nominal, USERS, 60.0, 0.05, OFFSETS, min_curb=0.05, curb_frontier=False).frame
    print(pooled[COLUMNS].to_string())
    pd.testing.assert_frame_equal(pooled[COLUMNS], serial[COLUMNS], check_exact=False, rtol=1e-6, atol=1e-9)
    assert (pooled["casters_over_m"] > 0).any() and (pooled["casters_over_m"] == 0).any()
