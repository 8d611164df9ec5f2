"""Exports read the store in chunks: the chunks make up the whole table, the CSV and the Parquet
dataset hold the store's rows, the summary from streamed aggregates equals the whole table's, a large
study leaves the CSV out and says so, a subset re-exports on its own, and a failed export leaves the
previous files."""

import json

import pandas as pd
import pytest

from wheeliekit.cli import main
from wheeliekit.reports import sweep_pages
from wheeliekit.reports.sweep_pages import export_study
from wheeliekit.sweeps import run_study, stream
from wheeliekit.sweeps.results import results_frame, summary_frame
from wheeliekit.sweeps.load import load_spec

STUDY = """
[study]
name = "torque-stream"
plant = "wheelie"
task = "liftoff-torque"
controllers = ["paper"]
[[axes]]
name = "user.stature"
grid = { start = 1.6, stop = 1.9, num = 4 }
[[axes]]
name = "user.offset"
values = [-0.05, 0.0, 0.1]
[sampling]
method = "random"
n = 3
seed = 5
ranges = { "user.mass" = [55.0, 100.0] }
"""


def same_rows(read: pd.DataFrame, stored: pd.DataFrame) -> None:
    """``read`` (from Parquet) holds ``stored``'s rows: the same columns and values, a missing value
    (None in a text column of the store, null in Parquet) counted as missing on both sides."""
    def plain(frame):
        frame = frame.reset_index(drop=True).astype(object)
        return frame.where(frame.notna(), None)
    pd.testing.assert_frame_equal(plain(read), plain(stored))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("stream")
    (folder / "study.toml").write_text(STUDY)
    spec = load_spec(folder / "study.toml")
    run_study(spec, folder / "out", workers=1)
    return spec, folder / "out"


def test_the_chunks_make_up_the_whole_table(study):
    spec, out = study
    whole, _ = results_frame(out)
    chunked = list(stream.result_chunks(out, rows=7))
    assert len(chunked) == -(-len(whole) // 7) == 6  # 36 points in chunks of 7
    pd.testing.assert_frame_equal(pd.concat(chunked, ignore_index=True), whole)


def test_the_exports_hold_the_stores_rows_and_the_summary_is_the_whole_tables(study, tmp_path):
    spec, out = study
    whole, _ = results_frame(out)
    files = export_study(out)
    written = (out / "results.csv").read_text()
    assert written == whole.to_csv(index=False)  # byte for byte what the whole table writes
    parquet = pd.read_parquet(files["results_parquet"])
    assert sorted(p.name for p in (out / "results.parquet").iterdir()) == ["part-00000.parquet"]
    same_rows(parquet, whole)
    plan = stream.column_plan(out)
    streamed = stream.summary_from_aggregates(stream.aggregates(out, spec, plan), spec)
    assert stream.aggregates(out, spec, plan).metric == "tau_liftoff"  # the first metric that varies
    grown = stream.Aggregates(["controller"], ["user.stature", "user.offset"], "tau_liftoff", sizes=[1, 1])
    for chunk in stream.result_chunks(out, rows=5, plan=plan):  # the arrays grow as new axis values come
        grown.add(chunk)
    assert grown.sizes == [4, 3] and grown.cells() == 12
    pd.testing.assert_frame_equal(stream.summary_from_aggregates(grown, spec), summary_frame(whole, spec))
    pd.testing.assert_frame_equal(streamed, summary_frame(whole, spec))


def test_a_large_study_gets_streamed_aggregates_and_no_csv(study, tmp_path, monkeypatch):
    """With the thresholds lowered to 10 and 20 points, the 36-point study is 'large': no results.csv,
    the page says so and draws the means, the summary is still the whole table's, every row is in the
    Parquet dataset (one file per chunk of 7 rows)."""
    spec, out = study
    whole, _ = results_frame(out)
    monkeypatch.setattr(sweep_pages, "FULL_PAGE_MAX", 10)
    monkeypatch.setattr(sweep_pages, "CSV_MAX_POINTS", 20)
    monkeypatch.setattr(stream, "CHUNK_ROWS", 7)
    monkeypatch.setattr(stream.result_chunks, "__defaults__", (7, None, None))
    files = export_study(out, to=tmp_path / "big")
    assert "results_csv" not in files and not (tmp_path / "big" / "results.csv").exists()
    parts = sorted((tmp_path / "big" / "results.parquet").iterdir())
    assert len(parts) == 6
    same_rows(pd.read_parquet(tmp_path / "big" / "results.parquet"), whole)
    expected = tmp_path / "expected.csv"
    summary_frame(whole, spec).to_csv(expected, index=False)
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "big" / "summary.csv"), pd.read_csv(expected))
    page = (tmp_path / "big" / "results.html").read_text(encoding="utf-8")
    assert "results.csv is not written above 20 points" in page and "the mean over its points" in page
    forced = export_study(out, to=tmp_path / "forced", csv=True)
    assert (tmp_path / "forced" / "results.csv").read_text() == whole.to_csv(index=False), forced


def test_a_subset_re_exports_on_its_own_partitioned_by_a_column(study, tmp_path, capsys):
    spec, out = study
    whole, _ = results_frame(out)
    args = ["sweep", "export", str(out), "--where", "user.offset=0.0", "--where", "user.mass=60:90",
            "--to", str(tmp_path / "sub"), "--partition-by", "user.stature", "--json"]
    assert main(args) == 0
    files = json.loads(capsys.readouterr().out)
    subset = whole[(whole["user.offset"] == 0.0) & whole["user.mass"].between(60, 90)].reset_index(drop=True)
    assert 0 < len(subset) < len(whole)
    read = pd.read_parquet(files["results_parquet"])
    read["user.stature"] = read["user.stature"].astype(float)  # the hive partition comes back as a category
    read = read.sort_values("point_id").reset_index(drop=True)[list(subset.columns)]
    same_rows(read, subset)
    assert {p.name for p in (tmp_path / "sub" / "results.parquet").iterdir()} == {
        f"user.stature={h:g}" for h in subset["user.stature"].unique()}


@pytest.mark.parametrize("args, message", [
    (["--where", "user.offset=0.0"], "--to"),
    (["--where", "nonsense", "--to", "SUB"], "NAME=VALUE"),
    (["--where", "user.mass=90:60", "--to", "SUB"], "LOW ≤ HIGH"),
    (["--where", "user.offset=0.5", "--to", "SUB"], "no point"),
    (["--partition-by", "nope", "--to", "SUB"], "not a column"),
])
def test_a_bad_export_request_is_one_line_and_writes_nothing(study, tmp_path, capsys, args, message):
    spec, out = study
    target = tmp_path / "SUB"
    code = main(["sweep", "export", str(out), *(str(target) if a == "SUB" else a for a in args)])
    _, err = capsys.readouterr()
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not target.exists()


def test_a_failed_export_leaves_the_previous_dataset(study, tmp_path, monkeypatch):
    spec, out = study
    export_study(out, to=tmp_path / "kept")
    before = pd.read_parquet(tmp_path / "kept" / "results.parquet")

    def broken(chunk, plan):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sweep_pages, "_parquet_ready", broken)
    with pytest.raises(OSError):
        export_study(out, to=tmp_path / "kept")
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "kept" / "results.parquet"), before)
    assert not [p for p in (tmp_path / "kept").iterdir() if p.name.endswith((".partial", ".old"))]


def test_a_resumed_run_skips_the_committed_positions(study, tmp_path):
    """The runner skips what the store holds by expansion position (a byte a point): a store with half
    the points deleted computes exactly the deleted half again."""
    import shutil
    import sqlite3

    spec, out = study
    copy = tmp_path / "half"
    shutil.copytree(out, copy)
    with sqlite3.connect(copy / "study.sqlite") as db:
        db.execute("DELETE FROM results WHERE seq % 2 = 1")
    summary = run_study(spec, copy, workers=1, resume=True)
    assert summary.skipped == 18 and summary.computed == 18 and summary.done == 36
    pd.testing.assert_frame_equal(results_frame(copy)[0].drop(columns=[c for c in results_frame(copy)[0]
                                                                     if c.startswith("run_")]),
                                  results_frame(out)[0].drop(columns=[c for c in results_frame(out)[0]
                                                                    if c.startswith("run_")]))


def test_the_dataset_reads_in_parts_with_pyarrow_and_dask(study, tmp_path):
    """The datasets without loading the whole: pyarrow reads one partition of the partitioned one by a
    filter, and Dask's lazy frame of the chunked one holds every row."""
    import pyarrow.dataset as ds

    dd = pytest.importorskip("dask.dataframe")
    spec, out = study
    whole, _ = results_frame(out)
    export_study(out, to=tmp_path / "parts", partition_by="user.offset")
    folder = tmp_path / "parts" / "results.parquet"
    one = ds.dataset(folder, format="parquet", partitioning="hive").to_table(  # a float partition is read as text
        filter=ds.field("user.offset") == "0.1").to_pandas()
    assert sorted(one["point_id"]) == sorted(whole.loc[whole["user.offset"] == 0.1, "point_id"])
    export_study(out, to=tmp_path / "chunks")  # the default layout: one file per chunk
    lazy = dd.read_parquet(str(tmp_path / "chunks" / "results.parquet"))
    assert int(lazy.shape[0].compute()) == len(whole)
    assert sorted(lazy["point_id"].compute().tolist()) == sorted(whole["point_id"].tolist())
