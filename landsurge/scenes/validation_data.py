"""Packaged experimental data for validation (dam break surge front, column height, wall pressure).

The CSV files live in ``landsurge/data/validation/``; each starts with ``#`` lines that
cite its source and give the scaling of its columns (see the README.md there). Dataset
names are the file names; the ``.csv`` suffix may be left out.
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

_SUFFIX = ".csv"
_COMMENT = "#"


def data_dir() -> Path:
    """Return the folder holding the packaged validation CSVs."""
    return Path(str(importlib.resources.files("landsurge") / "data" / "validation"))


def list_datasets() -> list[str]:
    """Return the file names of the packaged datasets, sorted (e.g. ``"buchner_2002_pressure_P1.csv"``)."""
    return sorted(path.name for path in data_dir().glob(f"*{_SUFFIX}"))


def dataset_path(name: str) -> Path:
    """Return the path of dataset ``name`` (with or without ``.csv``).

    Raises FileNotFoundError naming the available datasets when there is none.
    """
    file_name = name if name.endswith(_SUFFIX) else name + _SUFFIX
    available = list_datasets()
    if file_name not in available:
        raise FileNotFoundError(
            f"no validation dataset {name!r} in {data_dir()}; available: {', '.join(available)}"
        )
    return data_dir() / file_name


def load_dataset(name: str) -> pd.DataFrame:
    """Return dataset ``name`` as a DataFrame (the ``#`` source lines are skipped)."""
    return pd.read_csv(dataset_path(name), comment=_COMMENT)


def dataset_header(name: str) -> str:
    """Return the leading ``#`` lines of dataset ``name``, without the ``#`` markers.

    This is the citation of the source and the description of the scaling, one line
    per comment line, for quoting in reports.
    """
    lines = []
    with open(dataset_path(name), encoding="utf-8") as handle:
        for line in handle:
            if not line.startswith(_COMMENT):
                break
            lines.append(line[len(_COMMENT):].strip())
    return "\n".join(lines)


def experiment_series(
    name: str,
    time_column: str,
    value_column: str,
    *,
    time_factor: float = 1.0,
    value_factor: float = 1.0,
    where: Mapping[str, Any] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(t, v)`` from two columns of dataset ``name`` as float arrays.

    Rows are filtered by ``where`` (``{column: value}``, all must match), rows with NaN
    in either column are dropped, the rest are sorted by time, and the columns are
    multiplied by ``time_factor`` and ``value_factor`` (e.g. to turn ``t*sqrt(g/H)``
    back into seconds). Raises ValueError naming the file and its columns when a
    column is missing, and when the filter leaves no rows.
    """
    frame = load_dataset(name)
    _require_columns(name, frame, [time_column, value_column, *(where or {})])
    frame = _filter_rows(name, frame, where or {})
    pairs = frame[[time_column, value_column]].astype(float).dropna()
    pairs = pairs.sort_values(time_column, kind="stable")
    t = pairs[time_column].to_numpy(dtype=float) * time_factor
    v = pairs[value_column].to_numpy(dtype=float) * value_factor
    return t, v


def _require_columns(name: str, frame: pd.DataFrame, columns: list[str]) -> None:
    """Raise ValueError naming the file and its columns if any of ``columns`` is missing."""
    missing = [column for column in columns if column not in frame.columns]
    if missing:
        raise ValueError(
            f"dataset {dataset_path(name).name} has no column(s) {missing}; "
            f"available columns: {list(frame.columns)}"
        )


def _filter_rows(name: str, frame: pd.DataFrame, where: Mapping[str, Any]) -> pd.DataFrame:
    """Keep the rows where every ``column == value`` of ``where`` holds; raise if none do."""
    mask = np.ones(len(frame), dtype=bool)
    for column, value in where.items():
        mask &= (frame[column] == value).to_numpy()
    if not mask.any():
        present = {column: sorted(map(str, frame[column].dropna().unique())) for column in where}
        raise ValueError(
            f"dataset {dataset_path(name).name}: no rows match {dict(where)}; values present: {present}"
        )
    return frame[mask]
