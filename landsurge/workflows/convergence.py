"""``landsurge convergence``: the speed-accuracy trade of a scene, measured.

The scene runs at ``levels`` particle spacings, each half the one before (dx_k = dx_coarse / 2^k).  For each
level the table gives particles, steps, run time and each result's value and error.  The error is taken
against the experiment where there is one (the Zhou dam break: Buchner's P1 and the paper's front at
0.5 s; Martin & Moyce's Table 2), otherwise against the Richardson extrapolation of the three finest levels
where the results converge monotonically with a plausible order (0.5-4), otherwise against the finest level,
whose own error is then bounded by its last change (and a coarser level's by its difference from the finest
level plus that bound: the ``*_error_bound`` columns, which the presets quote).  That bound holds for a result
converging at first order or better; where its last change is more than half the change before it, the result is
marked ``not_converged`` and no bound is quoted (where its last two changes have one sign, a coarser level below the
finest level in that direction differs from the limit by at least its difference from the finest level: a lower
bound of its error, the ``*_error_lower`` columns).  The observed order of each
result is p = ln(|f_(k-1) - f_(k-2)| / |f_k - f_(k-1)|) / ln 2 for each consecutive triple (Roache 1998,
"Verification and Validation in Computational Science and Engineering", eqs. 5.4.1 and 5.4.3; Richardson
1911): f_exact ~ f_k + (f_k - f_(k-1)) / (2^p - 1).

Each level is a complete run folder ``DIR/dx_<dx>/``; a level whose folder holds a finished run of the same
resolved scene is reused (``--force`` reruns it), so an interrupted study resumes where it stopped.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np
import pandas as pd

from landsurge.output.files import atomic_write_text, read_timeseries, to_json_safe
from landsurge.scenes.loading import load_scene
from landsurge.scenes.schema import Scene, SceneError


@dataclass(frozen=True)
class ConvergenceMeasure:
    key: str
    label: str
    unit: str
    value: Callable[[Path, dict], float]          # (run folder, summary) -> value
    experiment: Optional[Callable[[], float]] = None  # the experiment's value, if there is one
    experiment_label: str = ""
    # (summary) -> why the run's value is only a bound (cut off by the model's end or the run's), else None
    cut_off: Optional[Callable[[dict], Optional[str]]] = None


def _runup_cut_off(summary: dict) -> Optional[str]:
    """Why a run's max_runup_m is not its run-up's maximum (valley runs' runup_status), else None."""
    status = summary.get("runup_status")
    if status == "overtopped":
        return "the water went over the top of the modelled far bank (a lower bound)"
    if status == "not_peaked":
        return "the run-up was still rising at the end of the run (a lower bound)"
    return None


def _summary_value(key):
    def get(_run_dir, summary):
        v = summary.get(key)
        return math.nan if v is None else float(v)
    return get


def _zhou_measures() -> list[ConvergenceMeasure]:
    from landsurge.workflows.validate import front_at, p1_onset, p1_plateau

    def plateau_exp():
        from landsurge.scenes.validation_data import experiment_series
        from landsurge.workflows.validate import window_mean

        te, pe = experiment_series("buchner_2002_pressure_P1.csv", "t_sqrt_g_over_H", "p_over_rho_g_H")
        return window_mean(te, pe, 3.3, 5.2)

    return [
        ConvergenceMeasure("p1_onset", "P1 onset t sqrt(g/H)", "-",
                           lambda d, s: p1_onset(read_timeseries(d)), lambda: 2.475, "Buchner (2002), 2.45-2.5"),
        ConvergenceMeasure("p1_plateau", "P1 mean over t sqrt(g/H) 3.3-5.2", "rho g H",
                           lambda d, s: p1_plateau(read_timeseries(d))[0], plateau_exp, "Buchner (2002)"),
        ConvergenceMeasure("front_0p5s_m", "front at t = 0.5 s", "m",
                           lambda d, s: front_at(read_timeseries(d), 0.5), lambda: 2.70, "Zhou et al. (1999) / the paper"),
    ]


def _martin_moyce_measures() -> list[ConvergenceMeasure]:
    from landsurge.workflows.validate import martin_moyce_deviation

    # the experiment is the reference: its "value" is the deviation itself and the error is that deviation
    return [ConvergenceMeasure("front_deviation", "front mean relative deviation from Table 2, T 0.8-3.0", "-",
                               lambda d, s: martin_moyce_deviation(read_timeseries(d)), lambda: 0.0,
                               "Martin & Moyce (1952) Table 2")]


VALLEY_MEASURES = [
    ConvergenceMeasure("max_wave_amplitude_m", "max wave amplitude", "m", _summary_value("max_wave_amplitude_m")),
    ConvergenceMeasure("max_runup_m", "max run-up", "m", _summary_value("max_runup_m"), cut_off=_runup_cut_off),
    ConvergenceMeasure("max_slide_speed_mps", "max slide speed", "m/s", _summary_value("max_slide_speed_mps")),
]


def measures_for_scene(scene: Scene) -> list[ConvergenceMeasure]:
    if scene.valley is not None:
        return VALLEY_MEASURES if scene.slide is not None else VALLEY_MEASURES[:2]
    names = {p.name for p in scene.probes}
    datasets = {e.dataset for e in scene.experiments}
    if {"P1", "front"} <= names and any("buchner" in d for d in datasets):
        return _zhou_measures()
    if "front" in names and any("martin_moyce" in d for d in datasets):
        return _martin_moyce_measures()
    # any other tank: the largest value of each probe over the run
    out = []
    for p in scene.probes:
        col = p.column
        out.append(ConvergenceMeasure(f"max_{col}", f"max of probe {p.name}", p.unit,
                                      lambda d, s, col=col: float(np.nanmax(read_timeseries(d)[col].to_numpy()))))
    return out


# ----------------------------------------------------------------------------- analysis
def observed_orders(values: list[float], ratio: float = 2.0) -> list[Optional[float]]:
    """Observed order of each consecutive triple (coarse to fine); None where the differences change sign
    (oscillatory) or do not shrink (not in the asymptotic range)."""
    out = []
    for a, b, c in zip(values[:-2], values[1:-1], values[2:]):
        d_coarse, d_fine = b - a, c - b
        if not all(map(math.isfinite, (a, b, c))) or d_fine == 0.0 or d_coarse == 0.0 \
                or (d_coarse > 0) != (d_fine > 0) or abs(d_fine) >= abs(d_coarse):
            out.append(None)
        else:
            out.append(math.log(abs(d_coarse) / abs(d_fine)) / math.log(ratio))
    return out


# an observed order outside this range is not trusted for an extrapolation: the scheme's formal order is 1-2, and
# a much higher apparent order comes from differences that happen to shrink (a run-up that peaks at the end
# of the run gave 6.4 on the reservoir study)
TRUSTED_ORDER = (0.5, 4.0)


def richardson(values: list[float], ratio: float = 2.0) -> tuple[Optional[float], Optional[float]]:
    """(extrapolated value, order) from the three finest levels; (None, None) without monotone convergence or
    with an observed order outside TRUSTED_ORDER."""
    if len(values) < 3:
        return None, None
    p = observed_orders(values[-3:], ratio)[0]
    if p is None or not TRUSTED_ORDER[0] <= p <= TRUSTED_ORDER[1]:
        return None, None
    return values[-1] + (values[-1] - values[-2]) / (ratio ** p - 1.0), p


def _last_changes(values: list[float]) -> Optional[tuple[float, float]]:
    """The last two changes (d_prev, d_last) of the finite values, coarse to fine; None with fewer than three."""
    vals = [v for v in values if math.isfinite(v)]
    if len(vals) < 3:
        return None
    return vals[-2] - vals[-3], vals[-1] - vals[-2]


def _not_converging(values: list[float]) -> Optional[str]:
    """Why the finest levels do not converge at first order or better (the last change more than half the one
    before it: the finest level's last change then does not bound its own error), else None (also with fewer
    than three finite values, where there is nothing to compare)."""
    changes = _last_changes(values)
    if changes is None or abs(changes[1]) <= 0.5 * abs(changes[0]):
        return None
    return (f"not converged at these levels: the last two changes, {changes[0]:+.3g} and {changes[1]:+.3g}, do not "
            "halve as a first-order convergence would, so the finest level's last change does not bound its error")


def _trend(values: list[float]) -> int:
    """+1 or -1 where the last two changes of the finite values have that sign, else 0."""
    changes = _last_changes(values)
    if changes is None or changes[0] * changes[1] <= 0:
        return 0
    return int(math.copysign(1, changes[1]))


def analyse(levels: list[dict], measures: list[ConvergenceMeasure]) -> tuple[list[dict], list[dict]]:
    """Fill each level's errors; return (levels, per-measure summaries)."""
    done = [lv for lv in levels if lv.get("status") == "ok"]
    summaries = []
    for m in measures:
        vals = [lv.get(m.key, math.nan) for lv in done]
        extrap, p = richardson(vals)
        if m.experiment is not None:
            ref, kind, label = float(m.experiment()), "experiment", m.experiment_label
        elif extrap is not None:
            ref, kind, label = extrap, "richardson", f"Richardson extrapolation (order {p:.2f})"
        else:
            ref, kind, label = (vals[-1] if vals else math.nan), "finest", "the finest level"
        for lv in levels:
            v = lv.get(m.key, math.nan)
            if lv.get("status") != "ok" or not math.isfinite(v):
                lv[f"{m.key}_error"] = math.nan
            elif kind == "experiment" and ref == 0.0:
                lv[f"{m.key}_error"] = v   # a deviation from the experiment is its own error
            else:
                lv[f"{m.key}_error"] = (v - ref) / abs(ref) if ref else math.nan
        # with the finest level as reference, its own error is unknown: bound it by the last change; every
        # coarser level's error is then at most its difference from the finest level plus that bound (the
        # triangle inequality), which for a first-order convergence is the true error to leading order.  Where
        # the last change is more than half the change before it, the levels are not converging at first order
        # and the last change bounds nothing: the result is marked not converged.  Where its last two changes
        # have one sign, its limit (if it has one) lies beyond the finest level in that direction, so a coarser
        # level on the other side of the finest level is at least its difference from it away from the limit:
        # that difference is a lower bound of its error
        not_converged = kind == "finest" and _not_converging(vals)
        if not_converged:
            trend = _trend(vals)
            for lv in done[:-1]:
                err = lv[f"{m.key}_error"]
                if trend and math.isfinite(err) and err * trend < 0:
                    lv[f"{m.key}_error_lower"] = abs(err)
        elif kind == "finest" and len(done) >= 2:
            last, prev = vals[-1], vals[-2]
            if math.isfinite(last) and math.isfinite(prev) and last:
                bound = abs(last - prev) / abs(last)
                done[-1][f"{m.key}_error_bound"] = bound
                for lv in done[:-1]:
                    err = lv[f"{m.key}_error"]
                    if math.isfinite(err):
                        lv[f"{m.key}_error_bound"] = abs(err) + bound
        orders = observed_orders(vals)
        if p is None and len(vals) >= 3:
            p = orders[-1]   # reported, though not used to extrapolate (outside TRUSTED_ORDER)
        entry = {"key": m.key, "label": m.label, "unit": m.unit, "reference": ref, "reference_kind": kind,
                 "reference_label": label, "richardson": extrap, "observed_order": p,
                 "orders_by_triple": orders, "values": vals}
        if not_converged:
            entry["not_converged"] = not_converged
            entry["trend"] = trend   # +1: rising as dx shrinks, so the coarser levels' lower bounds are 'low'
        cut = [f"dx = {lv['dx_m']:g} m: {lv[m.key + '_cut_off']}" for lv in done if lv.get(f"{m.key}_cut_off")]
        if cut:  # a bound is not a value: its differences between levels are not its error
            entry["invalid_reason"] = "not a converged quantity at these levels; " + "; ".join(cut)
        summaries.append(entry)
    return levels, summaries


# ----------------------------------------------------------------------------- running
def level_dir(out_dir: Path, dx: float) -> Path:
    return out_dir / f"dx_{dx:g}"


def _finished_same(run_dir: Path, scene: Scene) -> Optional[dict]:
    """The summary of a finished run of the same resolved scene in run_dir, else None."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
        old = Scene.model_validate(json.loads((run_dir / "scene.json").read_text()))
    except (OSError, ValueError):
        return None
    if summary.get("status") != "ok" or old.content_hash() != scene.content_hash():
        return None
    return summary


def run_convergence(scene_file, out_dir=None, *, levels=4, dx_coarse=None, overrides=(), force=False,
                    plots=True, progress=True, echo=print) -> dict:
    """Run the levels (reusing finished ones), analyse, and write convergence.csv/.xlsx/.json/.md/.png."""
    from landsurge.scenes.fidelity import level_of, scene_kind, scene_lengths
    from landsurge.workflows.runner import run_scene

    base = load_scene(scene_file, list(overrides))
    if levels < 2:
        raise SceneError("--levels: at least 2 (3 for an observed order)")
    if dx_coarse is None:
        dx_coarse = base.resolution.dx_m * 2 ** (levels - 1)   # the scene's spacing is the finest level
    out_dir = Path(out_dir) if out_dir is not None else Path("reports") / "convergence" / base.name
    out_dir.mkdir(parents=True, exist_ok=True)
    measures = measures_for_scene(base)
    depth, thickness = scene_lengths(base)
    # every level is validated before any runs, so a spacing the scene cannot take stops the study at once
    scenes = []
    for k in range(levels):
        dx = dx_coarse / 2 ** k
        scenes.append((dx, load_scene(scene_file, [*overrides, f"resolution.dx_m={dx!r}"])))
    rows = []
    for k, (dx, scene) in enumerate(scenes):
        run_dir = level_dir(out_dir, dx)
        summary = None if force else _finished_same(run_dir, scene)
        reused = summary is not None
        if summary is None:
            echo(f"level {k + 1}/{levels}: dx = {dx:g} m ... running into {run_dir}")
            start = time.perf_counter()
            result = run_scene(scene, run_dir, progress=progress, plots=plots)
            summary = result.summary
            echo(f"  {summary['status']}: {summary['n_fluid_particles']} fluid particles, {summary['n_steps']} steps, "
                 f"run {summary['run_time_s']:.1f} s (wall {time.perf_counter() - start:.1f} s)")
        else:
            echo(f"level {k + 1}/{levels}: dx = {dx:g} m: reusing the finished run in {run_dir}")
        row = {"level": level_of(depth, thickness, dx), "dx_m": dx, "depth_over_dx": depth / dx,
               "thickness_over_dx": None if thickness is None else thickness / dx,
               "status": summary.get("status"), "reused": reused,
               "n_fluid_particles": summary.get("n_fluid_particles"), "n_wall_particles": summary.get("n_wall_particles"),
               "n_steps": summary.get("n_steps"), "run_time_s": summary.get("run_time_s"),
               "compile_time_s": summary.get("compile_time_s"), "max_density_error": summary.get("max_density_error"),
               "fluid_particles_inside_slide": summary.get("fluid_particles_inside_slide"),
               "fluid_particles_below_ground": summary.get("fluid_particles_below_ground"),
               "threads": summary.get("threads"), "run_dir": str(run_dir.relative_to(out_dir))}
        n = (summary.get("n_fluid_particles") or 0) + (summary.get("n_wall_particles") or 0)
        row["particle_steps"] = n * (summary.get("n_steps") or 0)
        row["ns_per_particle_step"] = 1e9 * (summary.get("run_time_s") or math.nan) / max(row["particle_steps"], 1)
        if row["status"] == "ok":
            for m in measures:
                if m.cut_off is not None and m.cut_off(summary):
                    row[f"{m.key}_cut_off"] = m.cut_off(summary)
                try:
                    row[m.key] = m.value(run_dir, summary)
                except Exception as err:  # noqa: BLE001 - a result that cannot be measured is NaN, said so
                    row[m.key] = math.nan
                    echo(f"  {m.key}: not measured ({type(err).__name__}: {err})")
        rows.append(row)
    rows, summaries = analyse(rows, measures)
    from landsurge.scenes.fidelity import preset_for_level

    for row in rows:
        row["preset"] = preset_for_level(row["level"]) or ""
    result = {"scene": base.name, "scene_file": str(scene_file), "kind": scene_kind(base), "overrides": list(overrides),
              "slide_mode": base.slide.mode if base.slide is not None else None,
              "solver": base.solver.model_dump(mode="json"),
              "depth_m": depth, "thickness_m": thickness, "levels": rows, "measures": summaries,
              "machine": _machine(), "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    write_outputs(out_dir, result)
    return result


def _machine() -> str:
    import os
    import platform

    from landsurge.workflows.batch import available_cores

    return f"{platform.machine()}, {available_cores()} cores, {os.cpu_count()} CPUs, {platform.python_version()}"


def level_table(result: dict) -> pd.DataFrame:
    keys = [m["key"] for m in result["measures"]]
    cols = ["level", "preset", "dx_m", "depth_over_dx", "thickness_over_dx", "n_fluid_particles", "n_wall_particles",
            "n_steps", "run_time_s", "compile_time_s", "ns_per_particle_step", "max_density_error",
            "fluid_particles_inside_slide", "fluid_particles_below_ground", "threads", "status", "reused"]
    for k in keys:
        cols += [k, f"{k}_error", f"{k}_error_bound", f"{k}_error_lower"]
    frame = pd.DataFrame(result["levels"])
    for c in cols:
        if c not in frame:
            frame[c] = np.nan
    return frame[cols]


def order_table(result: dict) -> pd.DataFrame:
    rows = []
    for m in result["measures"]:
        rows.append({"measure": m["key"], "label": m["label"], "unit": m["unit"], "reference": m["reference"],
                     "reference_kind": m["reference_kind"], "reference_label": m["reference_label"],
                     "richardson_value": m["richardson"], "observed_order": m["observed_order"],
                     "orders_by_triple": " ".join("-" if p is None else f"{p:.2f}" for p in m["orders_by_triple"])})
    return pd.DataFrame(rows)


def write_outputs(out_dir: Path, result: dict) -> None:
    from landsurge.output.files import atomic_path

    levels, orders = level_table(result), order_table(result)
    with atomic_path(out_dir / "convergence.csv") as tmp:
        levels.to_csv(tmp, index=False)
    with atomic_path(out_dir / "convergence_orders.csv") as tmp:
        orders.to_csv(tmp, index=False)
    with atomic_path(out_dir / "convergence.xlsx") as tmp:
        with pd.ExcelWriter(tmp, engine="openpyxl") as xl:
            levels.to_excel(xl, sheet_name="levels", index=False)
            orders.to_excel(xl, sheet_name="orders", index=False)
    atomic_write_text(out_dir / "convergence.json", json.dumps(to_json_safe(result), indent=2))
    atomic_write_text(out_dir / "convergence.md", markdown(result))
    plot_convergence(result, out_dir / "convergence.png")


def _fmt(v, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    return f"{v:.{digits}g}"


def markdown(result: dict) -> str:
    ms = result["measures"]
    head = ["level r", "preset", "dx (m)", "H/dx", "T/dx", "fluid particles", "steps", "run time (s)",
            "density error", "inside slide / below ground"]
    head += [f"{m['label']} ({m['unit']}) / error" for m in ms]
    lines = [f"Convergence of `{result['scene']}` ({result['machine']})", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for lv in result["levels"]:
        cells = [_fmt(lv["level"]), lv.get("preset") or "", _fmt(lv["dx_m"]), _fmt(lv["depth_over_dx"]),
                 _fmt(lv.get("thickness_over_dx")), _fmt(lv.get("n_fluid_particles")), _fmt(lv.get("n_steps")),
                 _fmt(lv.get("run_time_s")), _fmt(lv.get("max_density_error"), 2),
                 f"{_fmt(lv.get('fluid_particles_inside_slide'))} / {_fmt(lv.get('fluid_particles_below_ground'))}"]
        for m in ms:
            err = lv.get(f"{m['key']}_error")
            bound = lv.get(f"{m['key']}_error_bound")
            e = f"{100 * err:+.1f} %" if err is not None and math.isfinite(err) else "-"
            lower = lv.get(f"{m['key']}_error_lower")
            if m["reference_kind"] == "finest" and bound is not None:
                e = f"(< {100 * bound:.2g} %)" if not err else f"{e} (< {100 * bound:.2g} %)"
            elif m.get("not_converged"):
                e = f"{e} (> {100 * lower:.2g} %)" if lower is not None else \
                    ("(not converged)" if not err else f"{e} (not converged)")
            cells.append(f"{_fmt(lv.get(m['key']), 4)} / {e}")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "| result | reference | observed order (finest triple) | orders by triple (coarse to fine) |",
              "|---|---|---|---|"]
    for m in ms:
        ref = f"{_fmt(m['reference'], 4)} ({m['reference_label']})"
        lines.append(f"| {m['label']} | {ref} | {_fmt(m['observed_order'])} | "
                     f"{' '.join('-' if p is None else f'{p:.2f}' for p in m['orders_by_triple']) or '-'} |")
    lines += ["", "Errors are relative, (value - reference) / |reference|; '-' in an order: the differences change "
              "sign or do not shrink (not in the asymptotic range). Against the finest level, (< x %) is the bound "
              "the presets quote: the finest level's last change, plus, for a coarser level, its difference from "
              "the finest level; (> x %), for a result whose changes do not halve from one level to the next (not "
              "converged at these levels) but whose last two changes have one sign, is a coarser level's "
              "difference from the finest level, a lower bound of its error."]
    for m in ms:
        if m.get("not_converged"):
            lines += ["", f"{m['label']}: {m['not_converged']}."]
    return "\n".join(lines) + "\n"


def plot_convergence(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    ms = result["measures"]
    levels = [lv for lv in result["levels"] if lv.get("status") == "ok"]
    dx = np.array([lv["dx_m"] for lv in levels])
    n = len(ms)
    fig, axes = plt.subplots(2, max(n, 2), figsize=(4.2 * max(n, 2), 7.2), squeeze=False)
    for k, m in enumerate(ms):
        ax = axes[0, k]
        vals = np.array([lv.get(m["key"], np.nan) for lv in levels], dtype=float)
        ax.plot(dx, vals, "o-", color="C0", label="landsurge")
        ax.ticklabel_format(axis="y", useOffset=False)
        if m["reference"] is not None and math.isfinite(m["reference"]) and m["reference_kind"] != "finest":
            ax.axhline(m["reference"], color="k", ls="--", lw=1, label=m["reference_label"])
        ax.set_xscale("log")
        ax.invert_xaxis()
        ax.set_xlabel("particle spacing dx (m)")
        ax.set_title(f"{m['label']} ({m['unit']})", fontsize=10)
        # the legend away from the reference line: below the data when the reference lies above all of it
        ref = m["reference"]
        above = ref is not None and math.isfinite(ref) and m["reference_kind"] != "finest" and \
            np.all(vals[np.isfinite(vals)] < ref)
        if above:
            lo, hi = ax.get_ylim()
            ax.set_ylim(lo - 0.35 * (hi - lo), hi)   # room under the data for the legend
        ax.legend(fontsize=7, loc="lower right" if above else "best")
        ax.grid(alpha=0.3)
    ax = axes[1, 0]
    for k, m in enumerate(ms):
        # a result that does not converge: only its lower bounds (where it has them) are errors it is known to have
        col = f"{m['key']}_error_lower" if m.get("not_converged") else f"{m['key']}_error"
        err = np.array([abs(lv.get(col, np.nan)) for lv in levels], dtype=float)
        ok = np.isfinite(err) & (err > 0)
        if ok.any():
            what = "vs finest, not converged: at least this" if m.get("not_converged") else f"vs {m['reference_kind']}"
            ax.loglog(dx[ok], 100 * err[ok], "o--" if m.get("not_converged") else "o-", color=f"C{k}",
                      label=f"{m['label']} ({what})")
    if dx.size >= 2:
        ref = np.array([dx.max(), dx.min()])
        for p, ls in ((1, ":"), (2, "-.")):
            ax.loglog(ref, 10.0 * (ref / ref[0]) ** p, color="grey", ls=ls, lw=1, label=f"order {p}")
    ax.invert_xaxis()
    ax.set_xlabel("particle spacing dx (m)")
    ax.set_ylabel("|relative error| (%)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    ax = axes[1, 1]
    t = np.array([lv.get("run_time_s") or np.nan for lv in levels], dtype=float)
    ax.loglog(dx, t, "s-", color="C3")
    for x_, t_, lv in zip(dx, t, levels):
        ax.annotate(f"{lv.get('n_fluid_particles', 0):,} p", (x_, t_), fontsize=7, textcoords="offset points",
                    xytext=(4, 4))
    ax.invert_xaxis()
    ax.set_xlabel("particle spacing dx (m)")
    ax.set_ylabel("run time (s)")
    ax.set_title("cost", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    for ax in axes.ravel():
        if ax.get_xscale() == "log" and dx.size:
            ax.set_xticks(dx)
            ax.set_xticklabels([f"{d:g}" for d in dx])
            ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
            ax.margins(x=0.12)
    for k in range(2, axes.shape[1]):
        axes[1, k].axis("off")
    if axes.shape[1] > 2:
        rows = [f"dx {lv['dx_m']:g} m: {lv.get('n_fluid_particles') or 0:,} water particles, "
                f"{lv.get('n_steps') or 0:,} steps, {lv.get('run_time_s') or float('nan'):.3g} s"
                for lv in levels]
        orders = [(f"{m['label']}: order {m['observed_order']:.2f}"
                   + ("" if m["richardson"] is not None or m["reference_kind"] == "experiment"
                      else " (outside 0.5-4: not used)")) if m["observed_order"] is not None
                  else f"{m['label']}: no order (not monotone)" for m in ms]
        orders += [f"{m['label']}: not converged (changes do not halve)" for m in ms if m.get("not_converged")]
        axes[1, 2].text(0.0, 1.0, "\n".join(["levels"] + rows + ["", "observed order (finest triple)"] + orders),
                        va="top", fontsize=8, transform=axes[1, 2].transAxes, family="monospace", wrap=True)
    fig.suptitle(f"Convergence of {result['scene']}: {len(result['levels'])} levels, dx halved each level", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
