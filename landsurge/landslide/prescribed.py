"""Prescribed landslide motion s(t) read from samples (measured or designed kinematics).

Used when the slide's motion is imposed rather than solved, e.g. to reproduce a laboratory slide
whose measured centre-of-mass trajectory is given (Grilli & Watts 2005 sec. 2 impose s(t) the same
way; Miao et al. sec. 4 use it as the alternative to the soil motion equation).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.interpolate import CubicSpline

from landsurge.landslide.dynamics import (FORCE_KEYS, WORK_KEYS, SlideLoads, budget_error, check_finite, check_step,
                                          state_record)


class PrescribedMotion:
    """s(t) from samples: C2 cubic spline through the samples (scipy.interpolate.CubicSpline, not-a-knot),
    so the motion passes exactly through every sample; v and a are its derivatives. Before the first
    sample: at rest at s[0]; after the last: constant s (v = a = 0), or, with ``stop_duration_s``, a uniform
    deceleration from the spline's end speed v_e to rest in that time (s = s_e + v_e tau - v_e tau^2 / (2 T)),
    for a record that ends while the slide still moves (a laboratory slide stopped by its rig after the last
    frame).

    Interpolation only, no physics: the spline is the kinematic input of Grilli & Watts (2005) eq. 1
    style imposed motion. ``first_row`` is the row number of the first sample in ``source`` (or ``rows``, the
    row number of every sample, for a file with comment or blank lines between them), used in
    error messages (1 for arrays, 2 for a file with a header line); ``columns``, the names of the time and
    position columns there, which the messages name too.
    """

    def __init__(self, times_s, positions_m, source: str = "<prescribed>", *, first_row: int = 1,
                 columns: tuple[str, str] | None = None, stop_duration_s: float | None = None,
                 rows=None):
        t = np.asarray(times_s, dtype=np.float64)
        s = np.asarray(positions_m, dtype=np.float64)
        if t.ndim != 1 or s.ndim != 1 or t.size != s.size:
            raise ValueError(f"{source}: times and positions must be 1-D of equal length, "
                             f"got shapes {t.shape} and {s.shape}")
        if t.size < 2:
            raise ValueError(f"{source}: a prescribed motion needs at least 2 samples, got {t.size}")
        in_column = [f" (column {c!r})" for c in columns] if columns else ["", ""]
        row = (lambda i: int(rows[i])) if rows is not None else (lambda i: i + first_row)
        for name, values, where in (("time", t, in_column[0]), ("position", s, in_column[1])):
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"{source}: row {row(i)}: {name} {float(values[i])!r}{where} is not a "
                                 f"finite number")
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(f"{source}: row {row(i)}: time {float(t[i])!r} s{in_column[0]} is not after the "
                             f"previous sample's {float(t[i - 1])!r} s (row {row(i - 1)}); times must strictly "
                             f"increase")
        self.source = source
        self.rows = np.asarray(rows, dtype=int) if rows is not None else np.arange(t.size) + first_row
        self.times_s = t.copy()
        self.positions_m = s.copy()
        self._spline = CubicSpline(t, s, bc_type="not-a-knot")
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)
        if stop_duration_s is not None and not (math.isfinite(stop_duration_s) and stop_duration_s > 0.0):
            raise ValueError(f"{source}: stop_duration_s {stop_duration_s!r} must be a finite number > 0 s")
        self.stop_duration_s = None if stop_duration_s is None else float(stop_duration_s)
        self.end_speed_mps = float(self._d1(t[-1]))

    @property
    def rest_s(self) -> float:
        """Time at which the slide comes to rest for good."""
        return self.end_s + (self.stop_duration_s or 0.0)

    @property
    def final_position_m(self) -> float:
        """Where the slide rests after the record (and its stop)."""
        return float(self.position_m(self.rest_s + 1.0))

    def offset(self, distance_m: float) -> "PrescribedMotion":
        """The same motion with every position moved by distance_m (the file gives the distance travelled)."""
        return PrescribedMotion(self.times_s, self.positions_m + float(distance_m), source=self.source,
                                stop_duration_s=self.stop_duration_s, rows=self.rows)

    def _stop(self, t, order: int):
        """Position (order 0), speed (1) or acceleration (2) in the stopping phase after the last sample."""
        T = self.stop_duration_s
        v = self.end_speed_mps
        tau = np.clip(np.asarray(t, dtype=np.float64) - self.times_s[-1], 0.0, T)
        moving = (np.asarray(t) - self.times_s[-1]) < T
        if order == 0:
            return self.positions_m[-1] + v * tau - 0.5 * v / T * tau ** 2
        if order == 1:
            return v * (1.0 - tau / T)
        return np.where(moving, -v / T, 0.0)

    @property
    def start_s(self) -> float:
        return float(self.times_s[0])

    @property
    def end_s(self) -> float:
        return float(self.times_s[-1])

    def _evaluate(self, fn, t, before, after, order):
        tt = np.asarray(t, dtype=np.float64)
        if self.stop_duration_s is not None:
            after = self._stop(tt, order)
        inside = np.clip(tt, self.times_s[0], self.times_s[-1])
        out = np.where(tt < self.times_s[0], before, np.where(tt > self.times_s[-1], after, fn(inside)))
        return float(out) if out.ndim == 0 else out

    def position_m(self, t):
        """s(t) in m (float or array, like t)."""
        return self._evaluate(self._spline, t, self.positions_m[0], self.positions_m[-1], 0)

    def speed_mps(self, t):
        """ds/dt in m/s; 0 before the first sample and after the last (or after the stop)."""
        return self._evaluate(self._d1, t, 0.0, 0.0, 1)

    def acceleration_mps2(self, t):
        """d2s/dt2 in m/s^2; 0 before the first sample and after the last (or after the stop)."""
        return self._evaluate(self._d2, t, 0.0, 0.0, 2)

    @classmethod
    def from_file(cls, path, time_column: str = "time_s", position_column: str = "s_m",
                  stop_duration_s: float | None = None) -> "PrescribedMotion":
        """Read samples from a .csv (pandas) or .xlsx (first sheet, openpyxl); row numbers in errors
        are the file's rows (a CSV's line numbers, counting its comment lines, which start with '#', and blank
        lines; a workbook's spreadsheet rows, the header being row 1).  Every problem with the file (unreadable,
        a column missing, a cell that is not a number, times that do not increase) is a ValueError that
        starts with the file's path and names the row or column."""
        path = Path(path)
        table, rows = _read_table(path)
        present = ", ".join(repr(str(c)) for c in table.columns) or "none"
        for column in (time_column, position_column):
            if column not in table.columns:
                raise ValueError(f"{path}: column {column!r} not found (columns present: {present})")
        columns = []
        for column in (time_column, position_column):
            columns.append(_numeric_column(table, column, path, rows))
        return cls(columns[0], columns[1], source=str(path), rows=rows, columns=(time_column, position_column),
                   stop_duration_s=stop_duration_s)


def _csv_data_rows(path: Path) -> list[int]:
    """Line numbers (from 1) of a CSV's data rows: the lines after the header that are neither blank nor comments
    (pandas skips both)."""
    lines = path.read_text(errors="replace").splitlines()
    kept = [k + 1 for k, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    return kept[1:]


def _read_table(path: Path):
    """The file's table (pandas DataFrame) and the file row of each of its rows; a file that cannot be read as its
    type is a ValueError."""
    import pandas as pd

    suffix = path.suffix.lower()
    if suffix not in (".csv", ".xlsx", ".xlsm"):
        raise ValueError(f"{path}: unsupported prescribed-motion file type {path.suffix!r}; use .csv or .xlsx")
    try:
        if suffix == ".csv":
            table = pd.read_csv(path, comment="#")
            rows = _csv_data_rows(path)
            if len(rows) != len(table):   # a quoted field over several lines: fall back to the count
                rows = [k + 2 for k in range(len(table))]
            return table, np.asarray(rows)
        table = pd.read_excel(path, sheet_name=0, engine="openpyxl")
        return table, np.arange(len(table)) + 2
    except Exception as err:  # noqa: BLE001 - pandas, csv, zip and xml errors alike: the file is unreadable
        kind = "CSV" if suffix == ".csv" else "an Excel workbook"
        reason = " ".join(str(err).split()) or type(err).__name__
        raise ValueError(f"{path}: cannot read the file as {kind}: {reason}") from None


def _numeric_column(table, column: str, path: Path, rows) -> np.ndarray:
    """A column's values as floats; the first empty or non-numeric cell is named with its row and text, which
    numeric coercion would have hidden."""
    import pandas as pd

    raw = table[column]
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        cell = raw.iloc[i]
        if cell is None or (isinstance(cell, float) and np.isnan(cell)):
            raise ValueError(f"{path}: row {rows[i]}: column {column!r} is empty (allowed: a finite number)")
        raise ValueError(f"{path}: row {rows[i]}: column {column!r} value {cell!r} is not a finite number")
    return values


class PrescribedDynamics:
    """Slide that follows a PrescribedMotion; same public API as SlideDynamics.

    The fluid force is recorded and its work accumulated; forces other than net_N = M a are 0
    because the motion is imposed. ``work()`` adds ``work_prescribed_J``, the work of the imposed
    kinematics (M a - Q_along at the mid-step, times ds), so the budget checks the spline's
    consistency (it does not close over a jump in v, e.g. samples that end while moving).
    """

    def __init__(self, loads_at: Callable[[float], SlideLoads], motion: PrescribedMotion, *, t0_s: float = 0.0):
        if not callable(loads_at):
            raise ValueError(f"loads_at must be callable (s_m -> SlideLoads), got {loads_at!r}")
        if not isinstance(motion, PrescribedMotion):
            raise ValueError(f"motion must be a PrescribedMotion, got {type(motion).__name__}")
        self.loads_at = loads_at
        self.motion = motion
        self.time_s = check_finite("t0_s", t0_s)
        self._sample(self.time_s)
        self._fluid = (0.0, 0.0)
        self._work = dict.fromkeys(WORK_KEYS, 0.0)
        self._work_prescribed = 0.0
        self._mass = self._mass_at(self.position_m)
        self._ke_initial = 0.5 * self._mass * self.speed_mps ** 2

    def _sample(self, t: float) -> None:
        self.position_m = self.motion.position_m(t)
        self.speed_mps = self.motion.speed_mps(t)
        self.acceleration_mps2 = self.motion.acceleration_mps2(t)

    def _mass_at(self, s: float) -> float:
        mass = self.loads_at(s).mass_kg
        if not mass > 0.0:
            raise ValueError(f"loads_at({s!r}) returned mass_kg = {mass!r}; it must be > 0")
        return mass

    def step(self, dt_s: float, fluid_along_N: float = 0.0, fluid_normal_N: float = 0.0) -> None:
        """Move to t + dt on the spline; the fluid force (held over the step) only does work."""
        dt = check_step(dt_s)
        qa, qn = float(fluid_along_N), float(fluid_normal_N)
        t_start, s_start = self.time_s, self.position_m
        t_mid = t_start + 0.5 * dt
        s_mid = self.motion.position_m(t_mid)
        driver_mid = self._mass_at(s_mid) * self.motion.acceleration_mps2(t_mid) - qa
        self.time_s = t_start + dt
        self._sample(self.time_s)
        ds = self.position_m - s_start
        self._work["work_fluid_J"] += qa * ds
        self._work_prescribed += driver_mid * ds
        self._fluid = (qa, qn)
        self._mass = self._mass_at(self.position_m)
        if not all(np.isfinite((self.position_m, self.speed_mps, self.acceleration_mps2, qa, qn))):
            raise FloatingPointError(f"prescribed slide state or fluid force non-finite in the step from "
                                     f"t = {t_start!r} s to t = {self.time_s!r} s")

    def forces(self) -> dict[str, float]:
        out = dict.fromkeys(FORCE_KEYS, 0.0)
        out["fluid_along_N"], out["fluid_normal_N"] = self._fluid
        out["net_N"] = self._mass * self.acceleration_mps2
        return out

    @property
    def is_static(self) -> bool:
        return self.speed_mps == 0.0 and self.acceleration_mps2 == 0.0

    def work(self) -> dict[str, float]:
        out = dict(self._work)
        out["work_prescribed_J"] = self._work_prescribed
        out["kinetic_energy_J"] = 0.5 * self._mass * self.speed_mps ** 2
        out["kinetic_energy_initial_J"] = self._ke_initial
        return out

    def energy_budget_error(self) -> float:
        """Budget including the imposed kinematics' work (see class docstring)."""
        return budget_error(self.work(), WORK_KEYS + ("work_prescribed_J",))

    def record(self) -> dict[str, float]:
        return state_record(self)
