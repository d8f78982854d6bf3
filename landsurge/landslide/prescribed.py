"""Prescribed landslide motion s(t) read from samples (measured or designed kinematics).

Used when the slide's motion is imposed rather than solved, e.g. to reproduce a laboratory slide
whose measured centre-of-mass trajectory is given (Grilli & Watts 2005 sec. 2 impose s(t) the same
way; Miao et al. sec. 4 use it as the alternative to the soil motion equation).
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
from scipy.interpolate import CubicSpline

from .dynamics import FORCE_KEYS, WORK_KEYS, SlideLoads, budget_error, check_finite, check_step, state_record


class PrescribedMotion:
    """s(t) from samples: C2 cubic spline through the samples (scipy.interpolate.CubicSpline, not-a-knot),
    so the motion passes exactly through every sample; v and a are its derivatives. Before the first
    sample: at rest at s[0]; after the last: constant s (v = a = 0).

    Interpolation only, no physics: the spline is the kinematic input of Grilli & Watts (2005) eq. 1
    style imposed motion. ``first_row`` is the row number of the first sample in ``source``, used in
    error messages (1 for arrays, 2 for a file with a header line); ``columns``, the names of the time and
    position columns there, which the messages name too.
    """

    def __init__(self, times_s, positions_m, source: str = "<prescribed>", *, first_row: int = 1,
                 columns: tuple[str, str] | None = None):
        t = np.asarray(times_s, dtype=np.float64)
        s = np.asarray(positions_m, dtype=np.float64)
        if t.ndim != 1 or s.ndim != 1 or t.size != s.size:
            raise ValueError(f"{source}: times and positions must be 1-D of equal length, "
                             f"got shapes {t.shape} and {s.shape}")
        if t.size < 2:
            raise ValueError(f"{source}: a prescribed motion needs at least 2 samples, got {t.size}")
        in_column = [f" (column {c!r})" for c in columns] if columns else ["", ""]
        for name, values, where in (("time", t, in_column[0]), ("position", s, in_column[1])):
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"{source}: row {i + first_row}: {name} {float(values[i])!r}{where} is not a "
                                 f"finite number")
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(f"{source}: row {i + first_row}: time {float(t[i])!r} s{in_column[0]} is not after the "
                             f"previous sample's {float(t[i - 1])!r} s (row {i - 1 + first_row}); times must strictly "
                             f"increase")
        self.source = source
        self.times_s = t.copy()
        self.positions_m = s.copy()
        self._spline = CubicSpline(t, s, bc_type="not-a-knot")
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

    @property
    def start_s(self) -> float:
        return float(self.times_s[0])

    @property
    def end_s(self) -> float:
        return float(self.times_s[-1])

    def _evaluate(self, fn, t, before, after):
        tt = np.asarray(t, dtype=np.float64)
        out = np.where(tt < self.times_s[0], before, np.where(tt > self.times_s[-1], after, fn(tt)))
        return float(out) if out.ndim == 0 else out

    def position_m(self, t):
        """s(t) in m (float or array, like t)."""
        return self._evaluate(self._spline, t, self.positions_m[0], self.positions_m[-1])

    def speed_mps(self, t):
        """ds/dt in m/s; 0 outside the sampled interval."""
        return self._evaluate(self._d1, t, 0.0, 0.0)

    def acceleration_mps2(self, t):
        """d2s/dt2 in m/s^2; 0 outside the sampled interval."""
        return self._evaluate(self._d2, t, 0.0, 0.0)

    @classmethod
    def from_file(cls, path, time_column: str = "time_s", position_column: str = "s_m") -> "PrescribedMotion":
        """Read samples from a .csv (pandas) or .xlsx (first sheet, openpyxl); row numbers in errors
        are spreadsheet rows (data index + 2, the header being row 1).  Every problem with the file (unreadable,
        a column missing, a cell that is not a number, times that do not increase) is a ValueError that
        starts with the file's path and names the row or column."""
        path = Path(path)
        table = _read_table(path)
        present = ", ".join(repr(str(c)) for c in table.columns) or "none"
        for column in (time_column, position_column):
            if column not in table.columns:
                raise ValueError(f"{path}: column {column!r} not found (columns present: {present})")
        columns = []
        for column in (time_column, position_column):
            columns.append(_numeric_column(table, column, path))
        return cls(columns[0], columns[1], source=str(path), first_row=2, columns=(time_column, position_column))


def _read_table(path: Path):
    """The file's table (pandas DataFrame); a file that cannot be read as its type is a ValueError."""
    import pandas as pd

    suffix = path.suffix.lower()
    if suffix not in (".csv", ".xlsx", ".xlsm"):
        raise ValueError(f"{path}: unsupported prescribed-motion file type {path.suffix!r}; use .csv or .xlsx")
    try:
        if suffix == ".csv":
            return pd.read_csv(path)
        return pd.read_excel(path, sheet_name=0, engine="openpyxl")
    except Exception as err:  # noqa: BLE001 - pandas, csv, zip and xml errors alike: the file is unreadable
        kind = "CSV" if suffix == ".csv" else "an Excel workbook"
        reason = " ".join(str(err).split()) or type(err).__name__
        raise ValueError(f"{path}: cannot read the file as {kind}: {reason}") from None


def _numeric_column(table, column: str, path: Path) -> np.ndarray:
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
            raise ValueError(f"{path}: row {i + 2}: column {column!r} is empty (allowed: a finite number)")
        raise ValueError(f"{path}: row {i + 2}: column {column!r} value {cell!r} is not a finite number")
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
