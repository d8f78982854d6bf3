"""Fidelity presets and the expected accuracy of a resolution, from the shipped convergence studies.

A scene's resolution is one number here, the **resolution level** r: the particle spacing relative to the
``standard`` preset's, which puts ``STANDARD_DEPTH_OVER_DX`` particles in the water depth H, or
``STANDARD_THICKNESS_OVER_DX`` in the slide's thickness T, whichever gives the smaller spacing::

    dx(r) = min(H / 40, T / 10) / r        r(dx) = min(H / 40, T / 10) / dx

Presets: ``draft`` r = 0.5, ``standard`` r = 1, ``fine`` r = 2, and ``screening`` (the empirical equations of
:mod:`landsurge.screening.equations`, no SPH).  Halving dx doubles r and costs about 8 times as much in 2D (4 times
the particles, twice the steps).

The expected error of a run at level r is read from the convergence study of the reference scene of its kind
(``landsurge convergence``, stored in ``landsurge/data/convergence/*.json``): the reservoir landslide for
scenes with a slide, the Zhou dam break for tanks; where the same study is also shipped run with another preset's
solver (``<study>.<preset>.json``, e.g. the ``fast`` preset's), a run with those settings reads that one.  Between
measured levels the error is interpolated in log(r) on log(|error|); outside them it is not extrapolated (a
coarser run is "worse than" the coarsest level's error, a finer one "better than" the finest's).  A result that
does not converge at the study's levels (``not_converged``) is quoted only by its lower bounds ("at least").  The figures are those of the reference scene, not
a bound for every scene: a scene far from its reference should be checked with its own convergence study.
"""
from __future__ import annotations

import json
import math
from importlib import resources
from typing import Optional

STANDARD_DEPTH_OVER_DX = 40.0
STANDARD_THICKNESS_OVER_DX = 10.0
PRESET_LEVELS = {"draft": 0.5, "standard": 1.0, "fine": 2.0}
FIDELITY_NAMES = ("screening", "draft", "standard", "fine")
# the reference convergence study of each kind of scene
REFERENCE_STUDY = {"slide": "reservoir_landslide", "tank": "dam_break_zhou", "valley": "reservoir_landslide"}


class FidelityError(ValueError):
    """A fidelity request the data cannot answer (the message says why and what is possible)."""


def controlling_lengths(depth_m: float, thickness_m: Optional[float]) -> float:
    """The standard spacing min(H / 40, T / 10) (T: the slide's thickness, None without a slide)."""
    ref = depth_m / STANDARD_DEPTH_OVER_DX
    if thickness_m is not None:
        ref = min(ref, thickness_m / STANDARD_THICKNESS_OVER_DX)
    return ref


def scene_lengths(scene) -> tuple[float, Optional[float]]:
    """(water depth H, slide thickness T or None) of a validated scene."""
    thickness = None
    if scene.slide is not None:
        from landsurge.scenes.slide import slide_shape

        thickness = float(slide_shape(scene.slide).thickness_m)
    return float(scene.water_depth_m), thickness


def dx_for_level(depth_m: float, thickness_m: Optional[float], level: float) -> float:
    return controlling_lengths(depth_m, thickness_m) / level


def level_of(depth_m: float, thickness_m: Optional[float], dx_m: float) -> float:
    return controlling_lengths(depth_m, thickness_m) / dx_m


def scene_level(scene) -> float:
    depth, thickness = scene_lengths(scene)
    return level_of(depth, thickness, scene.resolution.dx_m)


def preset_for_level(level: float) -> Optional[str]:
    for name, value in PRESET_LEVELS.items():
        if abs(level / value - 1.0) < 0.02:
            return name
    return None


def scene_kind(scene) -> str:
    return "slide" if scene.slide is not None else ("valley" if scene.valley is not None else "tank")


# ----------------------------------------------------------------------------- reference convergence data
def _reference_files(kind: str) -> list:
    """The shipped convergence studies of a kind of scene: ``<study>.json`` (the default preset's) first, then
    ``<study>.<variant>.json``, each the same study run with other solver settings (its ``overrides``)."""
    name = REFERENCE_STUDY.get(kind)
    if name is None:
        return []
    folder = resources.files("landsurge") / "data" / "convergence"
    main = folder / f"{name}.json"
    variants = sorted((f for f in folder.iterdir() if f.name.startswith(f"{name}.") and f.name.endswith(".json")
                       and f.name != main.name), key=lambda f: f.name)
    return [f for f in [main, *variants] if f.is_file()]


def reference_data(kind: str, solver: Optional[dict] = None) -> Optional[dict]:
    """The stored convergence study for a kind of scene (None if not shipped).  Given a run's ``solver`` settings
    (``scene.solver.model_dump(mode="json")``), the study measured with the same settings where one is shipped
    (for example the ``fast`` preset's), else the default preset's, whose differences the run is told."""
    studies = [json.loads(f.read_text()) for f in _reference_files(kind)]
    if not studies:
        return None
    if solver is not None:
        for data in studies:
            if data.get("solver") is not None and not _differences(solver, data["solver"]):
                return data
    return studies[0]


def study_label(data: dict) -> str:
    """The study's name, with the settings it was run with where they are not the scene's own."""
    overrides = [o for o in data.get("overrides") or [] if not str(o).startswith("resolution.")]
    return data["scene"] + (f" ({', '.join(overrides)})" if overrides else "")


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in d.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _differences(solver: dict, study_solver: dict) -> list[str]:
    """The settings of ``solver`` that differ from ``study_solver``, as "key (value, the study value)".  A setting
    the study does not record (one added to the schema after it was run) counts at its schema default, which is
    the behaviour from before the setting existed."""
    from landsurge.scenes.schema import SolverConfig

    mine, theirs = _flatten(solver), _flatten(study_solver)
    defaults = _flatten(SolverConfig().model_dump(mode="json"))
    theirs = {**{key: defaults[key] for key in mine if key not in theirs and key in defaults}, **theirs}
    return [f"{key} ({mine.get(key)!r}, the study {theirs.get(key)!r})" for key in sorted(set(mine) | set(theirs))
            if mine.get(key) != theirs.get(key)]


def solver_differences(scene) -> list[str]:
    """The solver settings of ``scene`` that differ from those its expected errors were measured with (the
    reference convergence study's scene with its overrides, the one shipped for these settings where there is
    one), as "key (value, the study value)"; empty when they are the same or no study is shipped for this kind
    of scene.  The study's settings are those stored in its convergence.json, so a change of the default preset
    after the study was run shows here too."""
    solver = scene.solver.model_dump(mode="json")
    data = reference_data(scene_kind(scene), solver)
    if data is None:
        return []
    if data.get("solver") is None:   # a study file without its settings cannot vouch for any run's solver
        return ["all settings (the study's convergence.json does not record its solver)"]
    return _differences(solver, data["solver"])


def _interp_error(levels, errors, level) -> tuple[float, str]:
    """|relative error| at ``level`` from measured (level, error) pairs: log-log interpolation inside,
    ('>=' coarsest / '<=' finest) outside.  Returns (value, qualifier)."""
    pairs = sorted((lv, abs(e)) for lv, e in zip(levels, errors) if e is not None and math.isfinite(e))
    if not pairs:
        return math.nan, "unknown"
    if level <= pairs[0][0] * (1 + 1e-9):
        return pairs[0][1], "=" if abs(level / pairs[0][0] - 1) < 0.02 else ">="
    if level >= pairs[-1][0] * (1 - 1e-9):
        return pairs[-1][1], "=" if abs(level / pairs[-1][0] - 1) < 0.02 else "<="
    for (l0, e0), (l1, e1) in zip(pairs[:-1], pairs[1:]):
        if l0 <= level <= l1:
            if abs(level / l0 - 1) < 0.02:
                return e0, "="
            if abs(level / l1 - 1) < 0.02:
                return e1, "="
            u = math.log(level / l0) / math.log(l1 / l0)
            if e0 > 0 and e1 > 0:
                return math.exp((1 - u) * math.log(e0) + u * math.log(e1)), "~"
            return (1 - u) * e0 + u * e1, "~"
    return math.nan, "unknown"


def level_errors(data: dict, key: str) -> list[Optional[float]]:
    """Each level's |relative error| in ``key``; where the reference is the finest level itself, its own error
    is unknown and its bound (the change from the level before) stands in."""
    out = []
    for row in data["levels"]:
        bound = row.get(f"{key}_error_bound")
        out.append(bound if bound is not None else row.get(f"{key}_error"))
    return out


def _lower_bound(data: dict, key: str, level: float) -> tuple[float, str]:
    """(error, qualifier) of a result that does not converge at the study's levels: at a level no finer than a
    level with a lower bound (``*_error_lower``: its difference from the finest level, where the last two changes
    have one sign), that bound, interpolated in log r between such levels, as 'at least' ('>='); finer than those, or
    without such bounds, unknown."""
    pairs = sorted((row["level"], row[f"{key}_error_lower"]) for row in data["levels"]
                   if row.get(f"{key}_error_lower") is not None and math.isfinite(row[f"{key}_error_lower"]))
    if not pairs or level > pairs[-1][0] * (1 + 0.02):
        return math.nan, "not_converged"
    value, _ = _interp_error([lv for lv, _ in pairs], [e for _, e in pairs], level)
    return value, ">="


def expected_errors(kind: str, level: float, slide_mode: Optional[str] = None,
                    solver: Optional[dict] = None) -> list[dict]:
    """Expected |relative error| of each measure of the reference study at resolution level ``level``:
    [{key, label, error, qualifier ('=' measured, '~' interpolated, '>=' / '<=' beyond the levels or a lower bound
    of a result that does not converge, 'unknown', 'not_converged'),
    reference_kind, study}].  The slide's speed is quoted only for a slide moved by the same mode as the
    reference's (the empirical motion does not depend on the water's resolution; a coupled one does).  ``solver``
    picks the study measured with the run's solver settings where one is shipped (:func:`reference_data`)."""
    data = reference_data(kind, solver)
    if data is None:
        return []
    levels = [row["level"] for row in data["levels"]]
    out = []
    for m in data["measures"]:
        value, qual = _interp_error(levels, level_errors(data, m["key"]), level)
        bounded = any(row.get(f"{m['key']}_error_bound") is not None and abs(row["level"] / level - 1) < 0.02
                      for row in data["levels"])
        if bounded and qual == "=":
            qual = "<="
        if m["key"] == "max_slide_speed_mps" and slide_mode is not None and slide_mode != data.get("slide_mode"):
            value, qual = math.nan, "unknown"
        if m.get("not_converged"):
            value, qual = _lower_bound(data, m["key"], level)
        if m.get("invalid_reason"):  # the study's values were bounds (a run-up cut off), not converged values
            value, qual = math.nan, "unknown"
        out.append({"key": m["key"], "label": m["label"], "error": value, "qualifier": qual,
                    "reference_kind": m["reference_kind"], "study": study_label(data),
                    "invalid_reason": m.get("invalid_reason"), "not_converged": m.get("not_converged"),
                    "direction": {1: "low", -1: "high"}.get(m.get("trend")) if m.get("not_converged") else None})
    return out


def level_for_target(kind: str, target: float, measure: Optional[str] = None,
                     solver: Optional[dict] = None) -> dict:
    """The coarsest measured level of the reference study (the one for ``solver``'s settings where shipped) whose
    |relative error| meets ``target`` in ``measure`` (default: every measure).  Raises FidelityError with the best
    value reached otherwise."""
    data = reference_data(kind, solver)
    if data is None:
        raise FidelityError(f"no convergence data for {kind} scenes; give resolution.dx_m or a fidelity preset")
    keys = [m["key"] for m in data["measures"]]
    if measure is not None and measure not in keys:
        raise FidelityError(f"--target-measure {measure!r}: the convergence study {data['scene']} has "
                            f"{', '.join(keys)}")
    invalid = {m["key"]: m.get("invalid_reason") or m["not_converged"] for m in data["measures"]
               if m.get("invalid_reason") or m.get("not_converged")}
    if measure in invalid:
        raise FidelityError(f"--target-measure {measure}: the convergence study of {data['scene']} does not know its "
                            f"error ({invalid[measure]}); choose another measure or give resolution.dx_m")
    use = [measure] if measure else [k for k in keys if k not in invalid]
    rows = sorted(data["levels"], key=lambda r: r["level"])
    best = None
    for row in rows:
        errs = [row.get(f"{k}_error_bound", row.get(f"{k}_error")) for k in use]
        if any(e is None or not math.isfinite(e) for e in errs):
            continue
        worst = max(abs(e) for e in errs)
        if best is None or worst < best[1]:
            best = (row, worst)
        if worst <= target:
            return {"level": row["level"], "error": worst, "measures": use, "study": study_label(data),
                    "preset": preset_for_level(row["level"])}
    reached = "no level has a known error" if best is None else \
        f"the best level (r = {best[0]['level']:g}) reaches {100 * best[1]:.3g} %"
    raise FidelityError(f"--target-error {target:g}: the convergence study of {data['scene']} does not meet "
                        f"{100 * target:.3g} % in {', '.join(use)}; {reached}. Ask for a larger error, or run "
                        f"`landsurge convergence` on this scene with finer levels")


def format_error(entry: dict) -> str:
    value = entry["error"]
    if entry.get("not_converged") and not entry.get("invalid_reason"):
        if not math.isfinite(value):
            return "unknown (not converged at the reference study's levels)"
        low = f" {entry['direction']}" if entry.get("direction") else ""
        return f"at least {100 * value:.2g} %{low} (not converged at the reference study's levels)"
    if not math.isfinite(value):
        if entry.get("invalid_reason"):
            return "unknown (the reference study's values were lower bounds)"
        return "unknown (the reference study's slide moves by another mode)" if entry["qualifier"] == "unknown" \
            and entry["key"] == "max_slide_speed_mps" else "unknown"
    q = {"=": "", "~": "about ", ">=": "at least ", "<=": "at most "}.get(entry["qualifier"], "")
    return f"{q}{100 * value:.2g} %"


def accuracy_lines(scene, summary: Optional[dict] = None) -> list[str]:
    """What every report and the command line say about a run's accuracy and cost: its level (preset), H/dx
    and T/dx, the expected error of each result from the reference convergence study, this run's cost and
    the other presets' expected errors with their cost scaled from this run (cost ~ r^3 in 2D)."""
    summary = summary or {}
    if scene.resolution.fidelity == "screening":
        return ["This run: fidelity 'screening', the empirical impulse-wave equations only (no SPH); their "
                "accuracy is that of the experiments they were fitted to, inside the validity ranges on the "
                "screening pages, and is unknown outside them. Cost: "
                f"{summary.get('run_time_s', 0.0):.2g} s."]
    kind = scene_kind(scene)
    depth, thickness = scene_lengths(scene)
    dx = scene.resolution.dx_m
    level = level_of(depth, thickness, dx)
    preset = preset_for_level(level)
    ratios = f"H/dx = {depth / dx:.3g}" + (f", T/dx = {thickness / dx:.3g}" if thickness is not None else "")
    name = f"fidelity '{preset}'" if preset else "a custom spacing"
    mode = scene.slide.mode if scene.slide is not None else None
    solver = scene.solver.model_dump(mode="json")
    errors = expected_errors(kind, level, mode, solver)
    data = reference_data(kind, solver)
    run_time = summary.get("run_time_s")
    cost = f"cost {run_time:.3g} s of run time" if run_time is not None else "cost not measured"
    if summary.get("compile_time_s") is not None:
        cost += f" (+{summary['compile_time_s']:.2g} s compile)"
    head = f"This run: {name} (resolution level r = {level:.3g}: {ratios}), {cost}."
    if not errors:
        return [head + " No convergence data is shipped for this kind of scene: run `landsurge convergence` to "
                "measure its accuracy."]
    against = {"experiment": "the experiment", "richardson": "the Richardson extrapolation",
               "finest": "the finest level"}
    lines = [head, f"Expected error (from the convergence study of {study_label(data)}, against "
             f"{' / '.join(sorted({against.get(e['reference_kind'], e['reference_kind']) for e in errors}))}): "
             + "; ".join(f"{e['label']} {format_error(e)}" for e in errors) + "."]
    if scene.name != data["scene"]:
        lines.append(f"These are the errors of {data['scene']}'s own results at this level ({kind} scenes' reference "
                     "study), not a measure of this scene's: run `landsurge convergence` on this scene to measure "
                     "its own.")
    differences = solver_differences(scene)
    if differences:
        lines.append("Caution: these errors were measured with the study's solver; this run's differs in "
                     + "; ".join(differences) + ", so they are not this run's: run `landsurge convergence` on this "
                     "scene to measure its own.")
    if run_time:
        others = []
        for other, lv in PRESET_LEVELS.items():
            if other == preset:
                continue
            est = run_time * (lv / level) ** 3
            errs = expected_errors(kind, lv, mode, solver)
            others.append(f"{other} (r = {lv:g}, dx = {dx_for_level(depth, thickness, lv):.3g} m): about "
                          f"{_duration(est)}, " + ", ".join(f"{e['label']} {format_error(e)}" for e in errs))
        lines.append("Other presets for this scene (cost scaled from this run as r^3): " + "; ".join(others) + ".")
    return lines


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.2g} s"
    if seconds < 7200:
        return f"{seconds / 60:.2g} min"
    return f"{seconds / 3600:.2g} h"
