"""Crash-safe file writers: atomic text/bytes, the run summary JSON and probe time series.

Every writer goes through :func:`atomic_path`: the content is written to a temporary
file in the destination folder, flushed to disk, and only then moved onto the final
name with :func:`os.replace` (atomic on POSIX and Windows within one file system).
A run that is killed mid-write therefore leaves either the previous file or the new
one, never a truncated file.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import uuid
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from openpyxl.utils import get_column_letter

TIME_COLUMN = "time_s"
_EXCEL_SHEET_NAME_MAX = 31
_SIGNIFICANT_DIGITS = 5
_MAX_DECIMALS = 6


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` if the block succeeds.

    The temporary name keeps the suffix of ``path`` (some writers pick the format from
    it) and is hidden (leading dot). Parent folders are created. If the block raises,
    the temporary file is removed and ``path`` is left untouched.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.stem}.{uuid.uuid4().hex[:12]}.tmp{target.suffix}")
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise

# a batch case folder's record of where the case came from (its table row and inputs), read by its report
CASE_INPUTS_FILE = "case_inputs.json"


def _fsync_file(path: Path) -> None:
    """Flush a closed file's content to disk before it is renamed into place."""
    with open(path, "rb+") as handle:
        os.fsync(handle.fileno())


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8, newlines untranslated) to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
    return Path(path)


def to_json_safe(obj: Any) -> Any:
    """Return ``obj`` converted to plain JSON types.

    numpy scalars and arrays become Python numbers and lists, tuples and sets become
    lists, paths become strings, pydantic models are dumped, and non-finite floats
    (NaN, +inf, -inf) become ``None`` (JSON ``null``). Dict keys become strings.
    """
    if isinstance(obj, Mapping):
        return {_json_key(key): to_json_safe(value) for key, value in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [to_json_safe(value) for value in obj]
    if isinstance(obj, np.ndarray):
        return to_json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        return to_json_safe(obj.item())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if obj is None or isinstance(obj, (str, int, bool)):
        return obj
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if hasattr(obj, "model_dump"):
        return to_json_safe(obj.model_dump(mode="json"))
    raise TypeError(f"cannot convert {type(obj).__name__} to JSON: {obj!r}")


def _json_key(key: Any) -> str:
    """Return a dict key as a JSON object key (always a string)."""
    if isinstance(key, np.generic):
        key = key.item()
    return key if isinstance(key, str) else str(key)


def write_summary_json(path: str | os.PathLike, summary: dict) -> Path:
    """Write ``summary`` as indented JSON (key order kept) atomically; return the path."""
    text = json.dumps(to_json_safe(summary), indent=2, sort_keys=False, allow_nan=False)
    return atomic_write_text(path, text + "\n")


def timeseries_frame(columns: Mapping[str, np.ndarray]) -> pd.DataFrame:
    """Check the probe columns and return them as a DataFrame in the given order.

    The first column must be ``time_s``; all columns must be 1-D with the same length.
    """
    names = list(columns)
    if not names or names[0] != TIME_COLUMN:
        raise ValueError(f"the first time-series column must be {TIME_COLUMN!r}, got {names}")
    arrays = {name: np.asarray(values) for name, values in columns.items()}
    n_rows = arrays[TIME_COLUMN].shape
    for name, values in arrays.items():
        if values.ndim != 1 or values.shape != n_rows:
            raise ValueError(
                f"time-series column {name!r} has shape {values.shape}, "
                f"expected 1-D like {TIME_COLUMN!r} {n_rows}"
            )
    return pd.DataFrame(arrays)


def write_timeseries(
    out_dir: str | os.PathLike,
    columns: dict[str, np.ndarray],
    stem: str = "timeseries",
) -> tuple[Path, Path]:
    """Write the probe time series to ``out_dir/<stem>.csv`` and ``out_dir/<stem>.xlsx``.

    ``columns`` maps column names (kept exactly, e.g. ``time_s``, ``P1_Pa``) to 1-D
    arrays; the first key must be ``time_s``. Both files are written atomically.
    Returns ``(csv_path, xlsx_path)``.
    """
    frame = timeseries_frame(columns)
    out = Path(out_dir)
    csv_path = atomic_write_text(out / f"{stem}.csv", frame.to_csv(index=False, lineterminator="\n"))
    xlsx_path = out / f"{stem}.xlsx"
    with atomic_path(xlsx_path) as tmp:
        _write_xlsx(tmp, frame, sheet_name=stem[:_EXCEL_SHEET_NAME_MAX])
    return csv_path, xlsx_path


def _write_xlsx(path: Path, frame: pd.DataFrame, sheet_name: str) -> None:
    """Write ``frame`` to one formatted sheet: frozen header, fitted widths, number formats."""
    with pd.ExcelWriter(path, engine="openpyxl") as writer:
        frame.to_excel(writer, sheet_name=sheet_name, index=False, freeze_panes=(1, 0))
        sheet = writer.sheets[sheet_name]
        for index, name in enumerate(frame.columns, start=1):
            letter = get_column_letter(index)
            sheet.column_dimensions[letter].width = max(len(str(name)) + 2, 10)
            number_format = excel_number_format(frame[name].to_numpy())
            for (cell,) in sheet.iter_rows(min_row=2, min_col=index, max_col=index):
                cell.number_format = number_format


def excel_number_format(values: np.ndarray) -> str:
    """Return an Excel number format showing about 5 significant digits of the largest value.

    Integer and boolean columns get ``"0"``; float columns get a fixed number of decimals
    (0 to 6) chosen from the largest finite magnitude, e.g. ``"0.0000"`` for times of a
    few seconds and ``"0.0"`` for pressures of thousands of pascals; anything else gets
    ``"General"``.
    """
    if values.dtype.kind in "biu":
        return "0"
    if values.dtype.kind != "f":
        return "General"
    finite = np.abs(values[np.isfinite(values)])
    largest = float(finite.max()) if finite.size else 0.0
    if largest == 0.0:
        decimals = 3
    else:
        decimals = _SIGNIFICANT_DIGITS - 1 - math.floor(math.log10(largest))
        decimals = min(max(decimals, 0), _MAX_DECIMALS)
    return "0." + "0" * decimals if decimals else "0"


def read_timeseries(out_dir: str | os.PathLike, stem: str = "timeseries") -> pd.DataFrame:
    """Read ``out_dir/<stem>.csv`` written by :func:`write_timeseries`."""
    return pd.read_csv(Path(out_dir) / f"{stem}.csv")
