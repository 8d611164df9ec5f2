"""Result tables as CSV with a column dictionary (name, unit, meaning) beside each."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from wheeliekit.files import replacing


def write_table(frame: pd.DataFrame, path: str | Path, columns: dict) -> Path:
    """Write ``frame`` to CSV and Parquet, and ``<stem>.columns.csv`` with each column's unit and
    meaning, each file whole or not at all (wheeliekit.files.replacing).

    ``path``: the CSV's path (the Parquet file is the same stem with .parquet);
    ``columns``: each column → (unit, meaning), blank for a column it does not name.
    Returns ``path`` as a Path."""
    path = Path(path)
    with replacing(path) as partial:
        frame.to_csv(partial, index=False)
    parquet = frame.copy()
    for c in parquet.columns:  # Parquet needs one type a column: mixed objects become text
        if parquet[c].dtype == object:
            parquet[c] = parquet[c].map(lambda v: v if v is None or isinstance(v, str) else str(v))
    with replacing(path.with_suffix(".parquet")) as partial:
        parquet.to_parquet(partial, index=False)
    write_dictionary(list(frame.columns), path.with_name(path.stem + ".columns.csv"), columns)
    return path


def write_dictionary(names: list, path: str | Path, columns: dict) -> Path:
    """Write the column dictionary of the columns ``names`` to the CSV ``path``: name, unit and meaning
    from ``columns`` (each column → (unit, meaning), blank for a column it does not name), whole or not
    at all. Returns ``path`` as a Path."""
    dictionary = pd.DataFrame([{"name": c, "unit": columns.get(c, ("", ""))[0],
                                "meaning": columns.get(c, ("", ""))[1]} for c in names],
                              columns=["name", "unit", "meaning"])
    with replacing(path) as partial:
        dictionary.to_csv(partial, index=False)
    return Path(path)
