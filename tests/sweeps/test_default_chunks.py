"""Chunks when a study sets none: a batch-simulated task gets wide chunks (one batch call each), the
others small tapered ones."""

from wheeliekit.sweeps.runner import _chunk_size
from wheeliekit.sweeps.shipped import load_shipped
from wheeliekit.sweeps.tasks import balance_simulate
from wheeliekit.sweeps.tasks.wheelie_simulate import BATCH_CHUNK


def test_a_population_study_without_chunk_runs_in_the_shipped_studys_chunks():
    shipped = load_shipped("wheelie_population_64k")
    assert shipped.chunk == BATCH_CHUNK == 2048
    users_own = shipped.model_copy(update={"chunk": 0})
    assert _chunk_size(users_own, 65536, 2) == _chunk_size(shipped, 65536, 2) == (2048, False)
    assert _chunk_size(users_own, 100, 2) == (50, False)  # a small study: one chunk per worker
    assert _chunk_size(users_own, 100, 1) == (100, False)


def test_a_point_by_point_task_keeps_small_tapered_chunks():
    pulsed = load_shipped("quick").model_copy(update={"scenario": "push-50N"})  # not the batch's: pulses
    assert not pulsed.chunk
    size, taper = _chunk_size(pulsed, 100, 2)
    assert size <= 32 and taper
    assert _chunk_size(pulsed, 100, 1)[1] is False


def test_the_quick_study_runs_in_batch_chunks():
    quick = load_shipped("quick")
    assert not quick.chunk
    assert _chunk_size(quick, 210, 2) == (balance_simulate.BATCH_CHUNK, False)
    assert _chunk_size(quick, 10, 2) == (5, False)  # at most an equal share per worker
