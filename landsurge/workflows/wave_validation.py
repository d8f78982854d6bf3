"""Validation against laboratory waves: the waves of a submarine slide (Zhou & Teng 2010, Case B) at two gauges,
and the run-up and surface profiles of a solitary wave on a plane beach (Synolakis 1987).

Each measure is a function of a run's result files, shared by ``landsurge validate`` and the tests, as for the
dam breaks (landsurge.workflows.validate).  The measured records are the NTHMP benchmark files shipped in
landsurge/data/validation with their source headers.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from landsurge.scenes.validation_data import dataset_path

ZHOU_TENG = "submarine_slide_zhou_teng"
SYNOLAKIS = "solitary_runup_synolakis"
G = 9.81

def run_scene_of(run_dir):
    """The scene a run ran (its scene.json: the resolved scene, spacing and fidelity both given)."""
    from landsurge.scenes.schema import Scene

    return Scene.model_validate(json.loads((Path(run_dir) / "scene.json").read_text()))


# ----------------------------------------------------------------------------- Zhou & Teng (2010), Case B
# the leading waves of a gauge record: excursions of one sign whose peak reaches this fraction of the record's
# largest |eta| over the compared window (smaller ones, the gauge's noise and the ripples between waves, are
# merged into their neighbours)
EXCURSION_FRACTION = 0.2
ZT_WINDOW_S = (0.0, 2.0)


@dataclass(frozen=True)
class Tolerances:
    """How close the simulated leading waves must come to the measured ones."""
    g2_amplitude: float       # relative, g2's crest, trough and crest
    g1_amplitude: float       # relative, g1's first trough
    time_s: float             # each extremum's time
    interval_s: float         # g2's crest-to-trough and trough-to-crest intervals
    label: str


# the targets (the validation run) and the CI variant's, at a spacing twice as coarse
ZT_TARGETS = Tolerances(0.20, 0.25, 0.10, 0.05, "validation")
ZT_CI = Tolerances(0.35, 0.40, 0.15, 0.08, "CI variant")


@dataclass(frozen=True)
class Extremum:
    value_m: float
    time_s: float


def zhou_teng_gauges() -> pd.DataFrame:
    """The measured gauge records g1_m, g2_m against time_s (time since release)."""
    return pd.read_csv(dataset_path("zhou_teng_2010_caseB_gauges"), comment="#")


def excursions(t, eta, window=ZT_WINDOW_S, fraction=EXCURSION_FRACTION) -> list[tuple[int, Extremum]]:
    """The record's excursions above and below the still water inside ``window``, in time order, as (sign,
    extremum): runs of one sign whose peak reaches ``fraction`` of the largest |eta| there; a smaller run between
    two of the same sign joins them."""
    t = np.asarray(t, float)
    eta = np.asarray(eta, float)
    keep = (t >= window[0]) & (t <= window[1]) & np.isfinite(eta)
    t, eta = t[keep], eta[keep]
    if t.size == 0:
        return []
    floor = fraction * float(np.max(np.abs(eta)))
    sign = np.sign(eta)
    runs = []
    start = 0
    for k in range(1, t.size + 1):
        if k == t.size or sign[k] != sign[start]:
            seg = slice(start, k)
            j = start + int(np.argmax(np.abs(eta[seg])))
            if sign[start] != 0 and abs(eta[j]) >= floor:
                runs.append((int(sign[start]), j))
            start = k
    merged: list[tuple[int, int]] = []
    for s, j in runs:
        if merged and merged[-1][0] == s:
            if abs(eta[j]) > abs(eta[merged[-1][1]]):
                merged[-1] = (s, j)
        else:
            merged.append((s, j))
    return [(s, Extremum(float(eta[j]), float(t[j]))) for s, j in merged]


def leading_waves(t, g1, g2) -> dict[str, Extremum | None]:
    """g2's leading crest, the trough after it and the crest after that; g1's first trough (None: not found)."""
    out: dict[str, Extremum | None] = dict.fromkeys(("g2_crest", "g2_trough", "g2_second_crest", "g1_trough"))
    seq = excursions(t, g2)
    first = next((k for k, (s, _) in enumerate(seq) if s > 0), None)
    if first is not None:
        names = ("g2_crest", "g2_trough", "g2_second_crest")
        for name, (_, ext) in zip(names, seq[first:first + 3]):
            out[name] = ext
    out["g1_trough"] = next((ext for s, ext in excursions(t, g1) if s < 0), None)
    return out


def best_lag_s(t_sim, e_sim, t_exp, e_exp, window=ZT_WINDOW_S, max_lag_s=0.6, step_s=0.005) -> float:
    """The time shift tau that best overlays the simulated record on the measured one, sim(t) against exp(t + tau)
    over ``window`` (least squares): tau > 0 when the simulated waves come early."""
    grid = np.arange(window[0], window[1] + 1e-9, step_s)
    sim = np.interp(grid, t_sim, e_sim)
    best, best_err = 0.0, math.inf
    for tau in np.arange(-max_lag_s, max_lag_s + 1e-9, step_s):
        exp = np.interp(grid + tau, t_exp, e_exp)
        err = float(np.mean((sim - exp) ** 2))
        if err < best_err:
            best, best_err = float(tau), err
    return best


def rms_over_height(t_sim, e_sim, t_exp, e_exp, window=ZT_WINDOW_S) -> float:
    """RMS of sim - measured over ``window``, in units of the measured peak-to-peak height there."""
    grid = np.arange(window[0], window[1] + 1e-9, 0.01)
    sim = np.interp(grid, t_sim, e_sim)
    exp = np.interp(grid, t_exp, e_exp)
    return float(np.sqrt(np.mean((sim - exp) ** 2)) / (exp.max() - exp.min()))


def zhou_teng_measures(frame: pd.DataFrame, study=ZHOU_TENG, tol: Tolerances = ZT_TARGETS) -> list:
    """The leading waves at g1 and g2 against the measured records (amplitudes, times, intervals), the constant
    time shift that best overlays each gauge, and each gauge's RMS difference over 0-2 s."""
    from landsurge.workflows.validate import Measure

    exp = zhou_teng_gauges()
    t = frame["time_s"].to_numpy()
    sim = leading_waves(t, frame["g1_m"].to_numpy(), frame["g2_m"].to_numpy())
    ref = leading_waves(exp["time_s"].to_numpy(), exp["g1_m"].to_numpy(), exp["g2_m"].to_numpy())
    found = []
    labels = {"g2_crest": "g2 leading crest", "g2_trough": "g2 trough", "g2_second_crest": "g2 crest after the trough",
              "g1_trough": "g1 first trough"}
    for key, label in labels.items():
        s, r = sim[key], ref[key]
        rel_tol = tol.g1_amplitude if key.startswith("g1") else tol.g2_amplitude
        if s is None:
            found.append(Measure(study, f"{label} [mm]", math.nan, r.value_m * 1e3, math.nan,
                                 f"within {rel_tol:.0%}", False))
            found.append(Measure(study, f"{label} time [s]", math.nan, r.time_s, math.nan,
                                 f"+- {tol.time_s:g} s", False))
            continue
        rel = s.value_m / r.value_m - 1.0
        found.append(Measure(study, f"{label} [mm]", s.value_m * 1e3, r.value_m * 1e3, rel,
                             f"within {rel_tol:.0%}", abs(rel) <= rel_tol))
        dt = s.time_s - r.time_s
        found.append(Measure(study, f"{label} time [s]", s.time_s, r.time_s, dt, f"+- {tol.time_s:g} s",
                             abs(dt) <= tol.time_s))
    for a, b, label in (("g2_crest", "g2_trough", "g2 crest-to-trough interval [s]"),
                        ("g2_trough", "g2_second_crest", "g2 trough-to-crest interval [s]")):
        if sim[a] is None or sim[b] is None:
            found.append(Measure(study, label, math.nan, ref[b].time_s - ref[a].time_s, math.nan,
                                 f"+- {tol.interval_s:g} s", False))
            continue
        value = sim[b].time_s - sim[a].time_s
        target = ref[b].time_s - ref[a].time_s
        found.append(Measure(study, label, value, target, value - target, f"+- {tol.interval_s:g} s",
                             abs(value - target) <= tol.interval_s))
    for gauge in ("g1", "g2"):
        lag = best_lag_s(t, frame[f"{gauge}_m"].to_numpy(), exp["time_s"].to_numpy(), exp[f"{gauge}_m"].to_numpy())
        found.append(Measure(study, f"{gauge} time shift that best overlays the record [s] (> 0: simulated early)",
                             lag, 0.0, lag, "reported, not a target", None))
    for gauge in ("g1", "g2"):
        rms = rms_over_height(t, frame[f"{gauge}_m"].to_numpy(), exp["time_s"].to_numpy(), exp[f"{gauge}_m"].to_numpy())
        found.append(Measure(study, f"{gauge} RMS difference over 0-2 s / measured peak-to-peak height", rms, 0.0, rms,
                             "reported, not a target", None))
    return found


def zhou_teng_variant(depth_m: float | None = None, stop_duration_s: float | None = None, overrides=(), path=None):
    """The Zhou & Teng scene with another still-water depth beyond the incline (the incline and everything on it
    unchanged: the flat bed moves down) or another stopping time: the two choices the paper leaves open."""
    from landsurge.scenes.loading import scene_file_data, scene_from_dict
    from landsurge.workflows.validate import study_path

    path = Path(path) if path is not None else study_path(ZHOU_TENG)
    data = scene_file_data(path)
    valley = data["valley"]
    if depth_m is not None:
        (x0, z0), (x1, z1), (x2, _), (x3, z3) = valley["profile_m"]
        level = float(valley["water_level_m"])
        slope = (z0 - z1) / (x1 - x0)
        rise = z0 - level              # the dry part of the incline above the still water
        toe = (rise + depth_m) / slope + x0
        valley["water_level_m"] = depth_m
        valley["profile_m"] = [[x0, depth_m + rise], [toe, 0.0], [x2, 0.0], [x3, z3 - level + depth_m]]
        data["name"] = f"{data['name']}_depth{depth_m:g}".replace(".", "p")
    if stop_duration_s is not None:
        data["slide"]["prescribed"]["stop_duration_s"] = stop_duration_s
        data["name"] = f"{data['name']}_stop{stop_duration_s:g}".replace(".", "p")
    return scene_from_dict(data, str(path), list(overrides))


def zhou_teng_figure(runs: dict[str, pd.DataFrame], path) -> Path:
    """Both gauges' simulated records (one line per run label) over the measured ones: time in s, elevation in
    mm."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exp = zhou_teng_gauges()
    fig, axes = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
    for ax, gauge, x in zip(axes, ("g1", "g2"), (0.251, 0.792)):
        keep = (exp["time_s"] >= -0.2) & (exp["time_s"] <= 2.5)
        ax.plot(exp["time_s"][keep], exp[f"{gauge}_m"][keep] * 1e3, "ko", ms=3, label="measured (Zhou & Teng 2010)")
        for label, frame in runs.items():
            ax.plot(frame["time_s"], frame[f"{gauge}_m"] * 1e3, lw=1.4, label=label)
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_ylabel("elevation [mm]")
        ax.set_title(f"gauge {gauge}, x = {x} m from the shoreline", fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")
    axes[-1].set_xlabel("time since release [s]")
    axes[-1].set_xlim(-0.2, 2.5)
    fig.suptitle("Submarine slide, Zhou & Teng (2010) Case B: SPH against the measured gauges", fontsize=11)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- Synolakis (1987)
BEACH_COT = 19.85
# the tolerances: profiles of the breaking wave (RMS), the run-up at each height run (relative)
PROFILE_RMS_TOL = 0.03          # in units of d
RUNUP_TOL = {0.3: 0.10, 0.1: 0.15, 0.2: 0.15}
# the measured run-up at H/d = 0.3: the two experiments at H/d 0.294 and 0.298 (0.542, 0.551) and the 0.55
RUNUP_AT_03 = 0.55
# the other heights are compared with the mean of the experiments within this fraction of their H/d (R/d grows as
# (H/d)^1.25, so a fixed H/d window would average a low wave with waves several times its height)
RUNUP_NEIGHBOURHOOD_FRACTION = 0.10


def synolakis_runup_data() -> pd.DataFrame:
    return pd.read_csv(dataset_path("synolakis_1987_runup"), comment="#")


def synolakis_profile_data() -> pd.DataFrame:
    return pd.read_csv(dataset_path("synolakis_1987_profiles"), comment="#")


def measured_runup(h_over_d: float) -> tuple[float, str]:
    """The measured R/d a run at H/d is compared with, and what it is."""
    if abs(h_over_d - 0.3) < 1e-9:
        return RUNUP_AT_03, "measured at H/d 0.294-0.298: 0.542, 0.551"
    data = synolakis_runup_data()
    near = data[(data["H_over_d"] - h_over_d).abs() <= RUNUP_NEIGHBOURHOOD_FRACTION * h_over_d + 1e-9]
    if near.empty:
        raise ValueError(f"no Synolakis experiment within {RUNUP_NEIGHBOURHOOD_FRACTION:.0%} of H/d = {h_over_d}")
    points = ", ".join(f"{h:g}: {r:g}" for h, r in zip(near["H_over_d"], near["R_over_d"]))
    return float(near["R_over_d"].mean()), f"mean of the experiments at H/d {points}"


@dataclass(frozen=True)
class BeachGeometry:
    """Where the shipped scene's beach and wave lie, from its profile: depth d, the toe and the shoreline."""
    depth_m: float
    toe_x_m: float
    shoreline_x_m: float

    @classmethod
    def of(cls, scene) -> "BeachGeometry":
        xs = [p[0] for p in scene.valley.profile_m]
        zs = [p[1] for p in scene.valley.profile_m]
        level = scene.valley.water_level_m
        bed = min(zs)
        toe = max(x for x, z in zip(xs, zs) if z == bed)
        return cls(level - bed, toe, toe + BEACH_COT * (level - bed))

    def data_x(self, x_m):
        """The data's x/d: from the shoreline, positive offshore."""
        return (self.shoreline_x_m - np.asarray(x_m, float)) / self.depth_m


def solitary_crest_offset_m(h_over_d: float, depth_m: float) -> float:
    """L = arccosh(sqrt(20)) d / gamma: the benchmark's crest lies this far before the toe at t = 0."""
    return math.acosh(math.sqrt(20.0)) * depth_m / math.sqrt(0.75 * h_over_d)


def synolakis_scene(h_over_d: float, overrides=(), path=None):
    """The shipped Synolakis scene with a wave of height H/d: the crest L before the toe, as the benchmark places
    it, and the flat bed lengthened where the wave's extent would reach the left wall."""
    from landsurge.scenes.initial_wave import half_extent_m
    from landsurge.scenes.loading import load_scene, scene_file_data, scene_from_dict
    from landsurge.workflows.validate import study_path

    path = Path(path) if path is not None else study_path(SYNOLAKIS)
    base = load_scene(path, list(overrides))
    geo = BeachGeometry.of(base)
    d = geo.depth_m
    height = h_over_d * d
    offset = solitary_crest_offset_m(h_over_d, d)
    # the tail behind the crest lies over the flat bed to 1 % of H (the benchmark's wave, not cut by the wall)
    reach = half_extent_m(height, d, fraction=0.01) + 4.0 * base.resolution.dx_m
    shift = max(0.0, reach + offset - geo.toe_x_m)
    data = scene_file_data(path)
    valley = data["valley"]
    x_left = float(valley["profile_m"][0][0])
    valley["profile_m"] = [[float(x) + shift if float(x) > x_left else float(x), float(z)] for x, z in valley["profile_m"]]
    valley["initial_wave"] = dict(valley["initial_wave"], height_m=height, crest_x_m=geo.toe_x_m + shift - offset)
    data["gauges"] = [dict(g, x_m=g["x_m"] + shift) for g in data.get("gauges") or []]
    # a lower wave starts further from the toe and runs up later: the run lasts as much longer as its crest's
    # extra distance takes at sqrt(g d), and 5 T more for its slower climb (the shipped H/d = 0.3 run peaks at
    # t/T = 33 of 45)
    base_offset = solitary_crest_offset_m(0.3, d)
    if offset > base_offset:
        t_unit = math.sqrt(d / G)
        data["time"] = dict(data["time"], t_end_s=float(data["time"]["t_end_s"]) + (offset - base_offset) /
                            math.sqrt(G * d) + 5.0 * t_unit)
    prof = synolakis_profile_data()
    measured = prof[np.isclose(prof["H_over_d"], h_over_d)]["t_over_T"]
    if len(measured):   # and past the last measured profile
        t_last = (float(measured.max()) + 5.0) * math.sqrt(d / G)
        data["time"] = dict(data["time"], t_end_s=max(float(data["time"]["t_end_s"]), t_last))
    shoreline_s = geo.shoreline_x_m - geo.toe_x_m
    data["name"] = f"{data['name']}_H{h_over_d:g}".replace(".", "p")
    data["description"] = (f"Synolakis (1987) solitary wave H/d = {h_over_d:g} on a 1:{BEACH_COT} beach, "
                           f"d = {d:g} m (shoreline {shoreline_s:g} m beyond the toe)")
    return scene_from_dict(data, str(path), list(overrides))


def simulated_profile(run_dir, t_over_T: float, geo: BeachGeometry, x_over_d, g=G):
    """eta/d of the run's water surface at t/T (the nearest output) at the data's x/d, read as the gauges read
    it: the highest water top (surface.npz: the top particle's centre + half a spacing) in the bin and its two
    neighbours (a bin of one spacing that a particle column has just left would read a row low); where they are
    all dry, the ground (no water)."""
    run_dir = Path(run_dir)
    data = np.load(run_dir / "surface.npz")
    scene = run_scene_of(run_dir)
    level = float(data["level_m"])
    t = t_over_T * math.sqrt(geo.depth_m / g)
    k = int(np.argmin(np.abs(data["time_s"] - t)))
    x = data["x_m"]
    top = data["z_m"][k]
    padded = np.concatenate([[np.nan], top, [np.nan]])
    stack = np.vstack([padded[:-2], padded[1:-1], padded[2:]])
    wet = np.isfinite(stack).any(axis=0)
    top3 = np.where(wet, np.nanmax(np.where(np.isfinite(stack), stack, -np.inf), axis=0), np.nan)
    xs = np.array([p[0] for p in scene.valley.profile_m])
    zs = np.array([p[1] for p in scene.valley.profile_m])
    ground = np.interp(x, xs, zs)
    eta = np.where(np.isfinite(top3), np.maximum(top3, ground), ground) - level
    # the data's x/d decreases along +x: interpolate on the increasing axis
    xd = geo.data_x(x)[::-1]
    return np.interp(np.asarray(x_over_d, float), xd, eta[::-1] / geo.depth_m)


def synolakis_profile_rms(run_dir, h_over_d: float, geo: BeachGeometry) -> dict[int, float]:
    """RMS of the simulated eta/d at the measured points, at each measured time t/T of this H/d."""
    prof = synolakis_profile_data()
    out = {}
    for t_over_T, rows in prof[np.isclose(prof["H_over_d"], h_over_d)].groupby("t_over_T"):
        sim = simulated_profile(run_dir, float(t_over_T), geo, rows["x_over_d"].to_numpy())
        out[int(t_over_T)] = float(np.sqrt(np.mean((sim - rows["eta_over_d"].to_numpy()) ** 2)))
    return out


def synolakis_measures(run_dir, h_over_d: float, study=SYNOLAKIS) -> list:
    """R/d against the measured run-up at this H/d; at H/d = 0.3 and 0.0185 also the profiles' RMS errors (targets
    at 0.3, reported at 0.0185, a resolution limit)."""
    from landsurge.workflows.validate import Measure

    run_dir = Path(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    geo = BeachGeometry.of(run_scene_of(run_dir))
    found = []
    runup = summary.get("max_runup_m")
    r_over_d = math.nan if runup is None else runup / geo.depth_m
    status = summary.get("runup_status", "")
    try:
        target, basis = measured_runup(h_over_d)
    except ValueError:
        target, basis = math.nan, ""
    tol = RUNUP_TOL.get(round(h_over_d, 4))
    rel = r_over_d / target - 1.0 if math.isfinite(target) else math.nan
    if tol is None:
        found.append(Measure(study, f"H/d = {h_over_d:g}: max run-up R/d ({basis}; run-up {status})", r_over_d, target,
                             rel, "reported, not a target", None))
    else:
        ok = status == "ok" and abs(rel) <= tol
        found.append(Measure(study, f"H/d = {h_over_d:g}: max run-up R/d ({basis}; run-up {status})", r_over_d, target,
                             rel, f"within {tol:.0%}", ok))
    if any(np.isclose(synolakis_profile_data()["H_over_d"], h_over_d)):
        target_rows = abs(h_over_d - 0.3) < 1e-9
        for t_over_T, rms in synolakis_profile_rms(run_dir, h_over_d, geo).items():
            found.append(Measure(study, f"H/d = {h_over_d:g}: profile at t/T = {t_over_T}, RMS eta/d", rms, 0.0, rms,
                                 f"<= {PROFILE_RMS_TOL:g}" if target_rows else "reported, not a target",
                                 rms <= PROFILE_RMS_TOL if target_rows else None))
    return found


def synolakis_profile_figure(run_dir, h_over_d: float, path) -> Path:
    """The simulated surface at each measured t/T over the measured points (x/d from the shoreline, offshore to
    the right, as Synolakis plots it), with the beach."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    geo = BeachGeometry.of(run_scene_of(run_dir))
    prof = synolakis_profile_data()
    prof = prof[np.isclose(prof["H_over_d"], h_over_d)]
    times = sorted(prof["t_over_T"].unique())
    fig, axes = plt.subplots(len(times), 1, figsize=(8.0, 1.9 * len(times) + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    xd = np.linspace(min(prof["x_over_d"].min(), -2.0) - 1.0, prof["x_over_d"].max(), 800)
    rms = synolakis_profile_rms(run_dir, h_over_d, geo)
    for ax, t_over_T in zip(axes, times):
        rows = prof[prof["t_over_T"] == t_over_T]
        ax.fill_between(xd, -xd / BEACH_COT, -1.0, where=xd < BEACH_COT, color="0.85", lw=0)
        ax.plot(xd, simulated_profile(run_dir, float(t_over_T), geo, xd), "C0", lw=1.4, label="SPH")
        ax.plot(rows["x_over_d"], rows["eta_over_d"], "ko", ms=2.5, label="measured (Synolakis 1987)")
        top = max(0.1, float(rows["eta_over_d"].max()) * 1.4)
        ax.set_ylim(-0.1 * top - 0.02, top)
        ax.set_ylabel("eta / d")
        ax.set_title(f"t/T = {t_over_T:g}: RMS {rms.get(int(t_over_T), math.nan):.3f} d", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("x / d from the initial shoreline (offshore positive)")
    fig.suptitle(f"Solitary wave H/d = {h_over_d:g} on a 1:{BEACH_COT} beach: SPH against Synolakis (1987)",
                 fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def synolakis_runup_figure(points: dict[float, float], path, label="SPH") -> Path:
    """R/d against H/d: the 77 measured run-ups and the simulated points on top."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = synolakis_runup_data()
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    ax.loglog(data["H_over_d"], data["R_over_d"], "o", mfc="none", mec="k", ms=4,
              label=f"measured, {len(data)} experiments (Synolakis 1987)")
    h = np.logspace(math.log10(0.004), math.log10(0.05), 50)
    ax.loglog(h, 2.831 * math.sqrt(BEACH_COT) * h ** 1.25, "k--", lw=0.8,
              label="run-up law R/d = 2.831 sqrt(cot beta) (H/d)^1.25 (non-breaking)")
    hs = sorted(points)
    ax.loglog(hs, [points[k] for k in hs], "C3s", ms=7, label=label, zorder=5)
    ax.set_xlabel("H / d")
    ax.set_ylabel("R / d")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"Run-up of solitary waves on a 1:{BEACH_COT} beach", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- SPH beside the screening
HELLER_RANGE = "granular_slide_heller_range"
# the relative distances their gauges covered (the at-distance relations' X range): the impact zone before is not
# in the fit
HELLER_X_MIN = 2.7


def screening_comparison(run_dir) -> pd.DataFrame:
    """SPH's wave beside the empirical screening's for a run: the maximum amplitude a_M, height H_M and the
    distance of the maximum x_M (from the impact point), and the far-bank run-up, with the screening evaluated at
    its own impact speed (the energy line, as `landsurge screen` gives it) and at the impact speed SPH's slide
    reached (so that a difference of the slide's speed is told apart from one of the wave)."""
    import dataclasses

    from landsurge.screening.adapter import scene_inputs
    from landsurge.screening.equations import screen

    run_dir = Path(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    scene = run_scene_of(run_dir)
    inputs, info = scene_inputs(scene)
    own = screen(inputs)
    v_sph = summary.get("impact_speed_mps")
    at_sph = screen(dataclasses.replace(inputs, slide_speed_mps=float(v_sph))) if v_sph else None
    impact_x = info["derivation"].get("impact_point_x_m")
    impact_x = math.nan if impact_x is None else float(impact_x)
    rows = []

    def add(name, sph, key):
        s_own = own.get(key)
        s_at = at_sph.get(key) if at_sph else None
        rows.append({"quantity": name, "sph": sph, "screening": s_own, "screening_at_sph_impact_speed": s_at,
                     "sph_over_screening": (sph / s_own) if (sph is not None and s_own) else math.nan,
                     "sph_over_screening_at_sph_speed": (sph / s_at) if (sph is not None and s_at) else math.nan})

    own["impact_speed_mps"] = info.get("impact_speed_mps")
    add("slide impact speed Vs [m/s]", v_sph, "impact_speed_mps")
    rows[-1]["screening_at_sph_impact_speed"] = v_sph
    rows[-1]["sph_over_screening_at_sph_speed"] = 1.0
    add("maximum wave amplitude a_M [m]", summary.get("max_wave_amplitude_m"), "amplitude_max_m")
    add("maximum wave height H_M [m]", summary.get("max_wave_height_m"), "wave_height_max_m")
    x_sph = summary.get("x_of_max_wave_amplitude_m")
    add("distance of the maximum x_M from the impact [m]",
        None if x_sph is None or not math.isfinite(impact_x) else x_sph - impact_x, "x_of_max_m")
    # Heller et al. measured from x/h = 2.7 on: SPH's maximum there (the envelope up to the far-bank toe), the
    # impact zone's piled-up water before it left out
    h = float(inputs.water_depth_m)
    toe = info["derivation"].get("far_bank_toe_x_m")
    env = pd.read_csv(run_dir / "envelope.csv")
    keep = (env["x_m"] >= impact_x + HELLER_X_MIN * h) & (env["x_m"] <= (toe if toe is not None else math.inf))
    far = env[keep & np.isfinite(env["max_elevation_m"])]
    if len(far):
        k = int(np.argmax(far["max_elevation_m"].to_numpy()))
        add(f"maximum wave amplitude from x/h = {HELLER_X_MIN} on [m]", float(far["max_elevation_m"].iloc[k]),
            "amplitude_max_m")
        add("its distance from the impact [m]", float(far["x_m"].iloc[k]) - impact_x, "x_of_max_m")
    add("far-bank run-up R [m]", summary.get("max_runup_m"), "runup_m")
    return pd.DataFrame(rows)
