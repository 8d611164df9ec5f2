"""Study specs → points → executors (local, Dask) → durable store."""

from wheeliekit.sweeps.load import load_spec
from wheeliekit.sweeps.points import Point, count_points, expand
from wheeliekit.sweeps.runner import RunSummary, run_study, study_status
from wheeliekit.sweeps.spec import StudySpec

__all__ = ["Point", "RunSummary", "StudySpec", "count_points", "expand", "load_spec", "run_study",
           "study_status"]
