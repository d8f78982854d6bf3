"""The screening as text: the table ``landsurge screen`` prints (:func:`format_table`), with each value's
validity against the experiments' ranges, and the validity notes the reports print."""
from __future__ import annotations

import math
from typing import Optional

from landsurge.screening.equations import INSIDE_VALIDITY_KEYS


# ----------------------------------------------------------------------------- the table and its notes
CLI_FIELDS = ("slide_speed_mps", "slide_volume_m3", "slide_thickness_m", "slide_width_m", "slide_density_kgm3",
              "slope_angle_deg", "water_depth_m", "distance_m", "angle_deg", "far_bank_angle_deg")
REQUIRED_WITHOUT_SCENE = CLI_FIELDS[:7]


def flag(field: str) -> str:
    return "--" + field.replace("_", "-")


GEN_2D = list(INSIDE_VALIDITY_KEYS)
AT_2D = GEN_2D + ["X", "x_over_x_M"]
KEYS_3D = ["3d_F", "3d_S", "3d_M", "3d_V", "3d_D", "3d_B", "3d_P", "3d_alpha_deg", "3d_gamma_deg", "3d_r_over_h"]
KEYS_WATTS = ["watts_slope_deg", "watts_d_over_b", "watts_T_over_b", "watts_gamma"]
ROWS = [  # (key or dotted path, label, unit, validity keys the value depends on)
    ("F", "slide Froude number F", "-", ["F"]),
    ("S", "relative slide thickness S", "-", ["S"]),
    ("M", "relative slide mass M", "-", ["M"]),
    ("D", "relative slide density D", "-", ["D"]),
    ("V", "relative slide volume V", "-", ["V"]),
    ("B", "relative slide width B = b/h (reported only)", "-", ["B"]),
    ("P", "impulse product parameter P", "-", ["P"]),
    ("alpha_deg", "slide impact angle alpha", "deg", ["alpha_deg"]),
    ("wave_height_max_m", "maximum wave height H_M", "m", GEN_2D),
    ("amplitude_max_m", "maximum wave amplitude a_M", "m", GEN_2D),
    ("x_of_max_m", "distance of the maximum x_M", "m", GEN_2D),
    ("period_max_s", "period of the maximum T_M", "s", GEN_2D),
    ("distance_m", "distance x", "m", ["X", "x_over_x_M"]),
    ("wave_height_at_distance_m", "wave height at x", "m", AT_2D),
    ("amplitude_at_distance_m", "wave amplitude at x", "m", AT_2D),
    ("period_at_distance_s", "wave period at x", "s", AT_2D),
    ("celerity_at_distance_mps", "wave celerity at x", "m/s", AT_2D),
    ("runup_m", "run-up on the far bank (Mueller 1995, unverified)", "m", AT_2D),
    ("synolakis_runup_m", "run-up, Synolakis (1987)", "m", AT_2D + ["synolakis_H_over_h"]),
    ("submerged_slide.amplitude_m", "submerged slide amplitude (Watts et al.)", "m", KEYS_WATTS),
]
ROWS_3D = [  # the manual's 3D relations (a slide into a wide basin): printed on request (--3d) for a 2D scene
    ("3d.first_crest_at_impact_zone_m", "3D first crest at the impact zone", "m", KEYS_3D[:-1]),
    ("3d.first_crest_m", "3D first crest at (r, gamma)", "m", KEYS_3D),
    ("3d.first_trough_m", "3D first trough at (r, gamma)", "m", KEYS_3D),
    ("3d.second_crest_m", "3D second crest at (r, gamma)", "m", KEYS_3D),
]
SHORT = {"x_over_x_M": "x/x_M", "X": "x/h", "alpha_deg": "alpha", "synolakis_H_over_h": "a/h at the run-up site",
         "3d_r_over_h": "3D r/h", "3d_alpha_deg": "3D alpha", "3d_gamma_deg": "3D gamma"}
# what the short names stand for, said once under the table where they appear
MEANINGS = {"X": "x/h: the distance over the depth", "x_over_x_M": "x/x_M: the distance over that of the maximum wave",
            "synolakis_H_over_h": "a/h at the run-up site: the wave amplitude there over the depth, against "
                                  "Synolakis' non-breaking limit 0.8183 (cot beta)^(-10/9)",
            "3d_r_over_h": "3D r/h: the radial distance over the depth",
            "B": "B = b/h: the slide width over the depth, reported only (the 2D relations do not contain it)"}


def _get(result, key):
    node = result
    for part in key.split("."):
        if not isinstance(node, dict):
            return None
        node = node.get(part)
    return node


def _short(key: str) -> str:
    if key in SHORT:
        return SHORT[key]
    if key.startswith("3d_"):
        return "3D " + key[3:]
    if key.startswith("watts_"):
        return key[6:].replace("_over_", "/")
    return key


def distinct_digits(value: float, bound: float, sig: int = 3, max_sig: int = 15) -> str:
    """``value`` to ``sig`` significant figures, or to more where that reads the same as ``bound`` (printed as
    ``{bound:g}``) or on the wrong side of it, so that a comparison with the bound shows the difference:
    3.3312 against 3.33 -> '3.331' ('3.331 > 3.33', not '3.33 > 3.33')."""
    value, shown = float(value), float(f"{float(bound):g}")
    side = (value > bound) - (value < bound)
    if not math.isfinite(value) or side == 0:
        return f"{value:.{sig}g}"
    for n in range(sig, max_sig + 1):
        text = f"{value:.{n}g}"
        v = float(text)
        if (v > shown) - (v < shown) == side:
            return text
    return repr(value)


def outside_text(key: str, entry: dict, name: Optional[str] = None) -> str:
    """Why a validity entry is outside its range, in a reader's terms: 'F = 0.523 < 0.86', 'x/h = 2.08 < 2.7'
    (``name``: the name to print, else the short name of ``key``)."""
    value, (lo, hi) = entry.get("value"), (list(entry.get("range") or [None, None]) + [None, None])[:2]
    name = name or _short(key)
    if value is None:
        return f"{name} undefined"
    if lo is not None and value < lo:
        return f"{name} = {distinct_digits(value, lo)} < {lo:g}"
    if hi is not None and value > hi:
        return f"{name} = {distinct_digits(value, hi)} > {hi:g}"
    return f"{name} = {value:.3g}"


def validity_text(validity: dict, keys) -> str:
    """'inside validity range', or 'OUTSIDE validity range (F = 7.2 > 6.83, ...)' for the failing keys."""
    entries = [(k, validity[k]) for k in keys if k in validity]
    if not entries:
        return ""
    bad = [outside_text(key, entry) for key, entry in entries if not entry["inside"]]
    return "inside validity range" if not bad else f"OUTSIDE validity range ({', '.join(bad)})"


def verdict_keys(validity: dict) -> list:
    """The validity keys that decide ``inside_validity`` (see :func:`screen`), in order."""
    return [k for k in list(INSIDE_VALIDITY_KEYS) + ["X", "x_over_x_M"] if k in validity]


def validity_verdict(result: dict) -> str:
    """Whether the 2D relations are used inside their validity ranges, in words: 'yes', or
    'no (F = 0.523 < 0.86, alpha = 20 < 30, ...)'."""
    validity = result.get("validity") or {}
    if result.get("inside_validity"):
        return "yes"
    bad = [outside_text(k, validity[k]) for k in verdict_keys(validity) if not validity[k].get("inside", True)]
    return "no" + (f" ({', '.join(bad)})" if bad else "")


def _table_lines(result, rows, used):
    lines = []
    for key, label, unit, vkeys in rows:
        value = _get(result, key)
        if value is None:
            continue
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        status = validity_text(result["validity"], vkeys)
        used.update(k for k in vkeys + [key] if k in result["validity"] and
                    (k == key or not result["validity"][k]["inside"]))
        lines.append(f"{label:<52} {text:>10} {unit:<4} {status}".rstrip())
    return lines


def format_table(result: dict, three_d: bool = True) -> str:
    """The screening as text: the 2D relations and run-up, each value with its validity, the verdict in words,
    what the short names mean; the 3D relations (a slide into a wide basin) only with ``three_d``."""
    lines, used = [], set()
    if result.get("scene"):
        lines.append(f"scene {result['scene']}: impact speed {result['impact_speed_mps']:.3g} m/s")
        lines.append(f"distance: {result.get('distance_basis')}")
    lines += _table_lines(result, ROWS, used)
    if result.get("synolakis_non_breaking") is not None:
        lines.append(f"{'Synolakis: the wave runs up without breaking':<52} "
                     f"{'yes' if result['synolakis_non_breaking'] else 'no':>10}")
    lines.append(f"inside the formulas' validity ranges (2D): {validity_verdict(result)}")
    three = result.get("3d") or {}
    if three_d:
        block = _table_lines(result, ROWS_3D, used)
        if block or three.get("note"):
            lines.append("")
            lines.append("3D relations (a slide into a wide basin; optional):")
            lines += block
            if three.get("note"):
                lines.append(f"3D: {three['note']}")
    elif any(_get(result, key) is not None for key, *_ in ROWS_3D):
        lines.append("(the relations for a slide into a wide basin are left out for a 2D cross-section: "
                     "--3d adds them)")
    notes = [MEANINGS[k] for k in MEANINGS if k in used]
    if notes:
        lines.append("")
        lines += [f"  {n}" for n in notes]
    return "\n".join(lines)
