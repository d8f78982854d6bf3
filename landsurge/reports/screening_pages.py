"""The case report's screening pages: the empirical screening beside SPH, and each value's validity against the
experiments' ranges, in a reader's words."""
from __future__ import annotations



from landsurge.reports.pages import _get, _note, _paragraphs, _ratio, _table, fmt


def _counted(entry):
    """Whether a validity entry decides ``inside_validity`` (the 2D set; entries without ``applies_to`` too)."""
    applies = str(entry.get("applies_to", "2d"))
    return applies.startswith("2d") and "not in inside_validity" not in applies


# the reader's names of screening.json's validity keys (the code's names never reach the page)
_VALIDITY_NAMES = {"F": "F, slide Froude number", "S": "S, relative thickness", "M": "M, relative mass",
                   "P": "P, impulse product", "alpha_deg": "α, slide impact angle (°)", "D": "D, relative density",
                   "V": "V, relative volume", "B": "B = b/h, relative width", "X": "x/h, the distance over the depth",
                   "x_over_x_M": "x/x_M, the distance over that of the maximum wave",
                   "synolakis_H_over_h": "a/h at the run-up site (wave amplitude over the depth)",
                   "watts_slope_deg": "slope angle θ (°)", "watts_d_over_b": "d/b, submergence over length",
                   "watts_T_over_b": "T/b, thickness over length", "watts_gamma": "γ, relative density"}
_VALIDITY_SYMBOLS = {"alpha_deg": "α", "X": "x/h", "x_over_x_M": "x/x_M", "synolakis_H_over_h": "a/h",
                     "watts_slope_deg": "θ", "watts_d_over_b": "d/b", "watts_T_over_b": "T/b", "watts_gamma": "γ"}
_VALIDITY_GROUPS = {"2d": "2D relations", "2d at distance": "2D, at the run-up site",
                    "2d (reported, not in inside_validity)": "reported only (not in the 2D relations)",
                    "run-up (Synolakis)": "Synolakis run-up (non-breaking limit)", "3d": "3D relations",
                    "submerged slide": "submerged slide (Watts et al.)"}
# what the symbols in a verdict stand for
_SYMBOL_MEANINGS = {"X": "x/h: the distance over the depth", "x_over_x_M": "x/x_M: the distance over that of the "
                    "maximum wave", "synolakis_H_over_h": "a/h: the wave amplitude at the run-up site over the depth"}


def _validity_name(key):
    if key in _VALIDITY_NAMES:
        return _VALIDITY_NAMES[key]
    return ("3D " + _VALIDITY_NAMES.get(key[3:], key[3:].replace("_over_", "/").replace("_", " "))
            if key.startswith("3d_") else key.replace("_over_", "/").replace("_", " "))


def _outside_texts(scr):
    """The inputs that put the screening outside its validity ranges (those that decide it), each with its value
    and the bound it crosses in digits that show the difference: ['F = 0.523 < 0.86', 'α = 20 < 30', ...]."""
    from landsurge.screening.text import outside_text

    return [outside_text(k, v, name=_VALIDITY_SYMBOLS.get(k, k)) for k, v in (scr.get("validity") or {}).items()
            if isinstance(v, dict) and _counted(v) and not v.get("inside", True)]


def _validity_value(v):
    """A validity entry's value; outside its range, in the digits that show how it differs from the bound."""
    from landsurge.screening.text import distinct_digits

    value = _get(v, "value")
    lo, hi = (list(v.get("range") or [None, None]) + [None, None])[:2]
    if value is None:
        return "n/a"
    bound = lo if lo is not None and value < lo else hi if hi is not None and value > hi else None
    if bound is None:
        return fmt(value)
    shown = float(_bound_text(bound))   # against the bound as the page prints it
    text = fmt(value)
    return text if (float(text) < shown) == (value < shown) and float(text) != shown else \
        distinct_digits(value, shown)


def _bound_text(bound):
    """A validity range's bound as printed: its own digits (10.02, not 10.0), at most 4 (0.2989)."""
    return f"{bound:.4g}"


_UNITS = (("_mps2", "m/s²"), ("_mps", "m/s"), ("_kgm3", "kg/m³"), ("_m3", "m³"), ("_m2", "m²"), ("_deg", "°"),
          ("_m", "m"), ("_s", "s"))


def _label_with_unit(key):
    """'slide_speed_mps' -> 'slide speed (m/s)'."""
    for suffix, unit in _UNITS:
        if key.endswith(suffix):
            return f"{key[:-len(suffix)].replace('_', ' ')} ({unit})"
    return key.replace("_", " ")


def _screening_rows(scr, s):
    rows = []

    def add(label, skey, sph_key, unit):
        sv = _get(scr, skey)
        if sv is None and skey not in scr:
            return
        pv = _get(s, sph_key) if sph_key else None
        ratio = _ratio(sv, pv)
        rows.append([label, fmt(sv, unit), fmt(pv, unit) if sph_key else "—",
                     fmt(ratio, "", 2) if ratio is not None else "—"])

    add("Impact speed (screening: energy line of the centroid; SPH: front entering the water)",
        "impact_speed_mps", "impact_speed_mps", "m/s")
    add("Maximum wave amplitude", "amplitude_max_m", "max_wave_amplitude_m", "m")
    add("Distance of the maximum amplitude (SPH: x of the maximum)", "x_of_max_m", "x_of_max_wave_amplitude_m", "m")
    add("Maximum wave height", "wave_height_max_m", "max_wave_height_m", "m")
    add("Wave period at the maximum", "period_max_s", None, "s")
    add("Wave amplitude at the run-up site", "amplitude_at_distance_m", None, "m")
    add("Wave height at the run-up site", "wave_height_at_distance_m", None, "m")
    add("Run-up (screening)", "runup_m", "max_runup_m", "m")
    add("Run-up (Synolakis 1987)", "synolakis_runup_m", "max_runup_m", "m")
    watts = scr.get("submerged_slide")
    if isinstance(watts, dict) and watts.get("amplitude_m") is not None:
        rows.append(["Submerged slide amplitude (Watts et al.)", fmt(watts["amplitude_m"], "m"), "—", "—"])
    return rows


# the screening inputs in the reader's words; the 3D propagation angle does not apply to a 2D cross-section
_INPUT_LABELS = {"slide_speed_mps": "slide impact speed Vs (m/s)", "slide_volume_m3": "slide volume (m³ per m)",
                 "slide_thickness_m": "slide thickness s (m)", "slide_width_m": "slide width b (m)",
                 "slide_density_kgm3": "slide density (kg/m³)", "slope_angle_deg": "slope angle α (°)",
                 "water_depth_m": "water depth h (m)", "distance_m": "distance x to the run-up site (m)",
                 "water_density_kgm3": "water density (kg/m³)", "gravity_mps2": "gravity g (m/s²)",
                 "far_bank_angle_deg": "far-bank angle β (°)", "slide_length_m": "slide length (m)",
                 "submergence_m": "water depth over the slide (m)"}
_INPUTS_3D_ONLY = ("angle_deg",)


# code names in the bases of a screening.json written before they were put in words
_OLD_BASES = (("wave at distance_m (H, a, L = T c there)", "the wave at the distance x (its H, a and L = T c there)"),
              ("slide_width_m = 1, slide_volume_m3 = cross-section area x 1 m",
               "slide width b = 1 m, slide volume = its cross-section area x 1 m"),
              ("valley.water_level_m - lowest profile z",
               "the still-water level (valley.water_level_m) minus the lowest profile point"),
              ("is in submerged_slide", "is given beside them"))


def _reader_words(text):
    for old, new in _OLD_BASES:
        text = text.replace(old, new)
    return text


def _screening_page(case):
    def draw(fig):
        scr, s = case.screening, case.summary
        if scr is None:
            _note(fig, "Screening not available: the result folder has no screening.json.\n"
                       "The empirical estimates need it; the SPH results stand on their own.")
            return
        fig.text(0.05, 0.895, "Empirical screening (no SPH run)" if s.get("fidelity") == "screening" else
                 "Empirical screening and SPH", fontsize=11, weight="bold", va="top")
        if s.get("fidelity") == "screening":   # no SPH run: no SPH column to compare with
            y = _table(fig, 0.05, 0.87, [0.38, 0.16], ["Quantity", "Screening"],
                       [row[:2] for row in _screening_rows(scr, s)], fontsize=8.5, aligns=["left", "right"])
        else:
            y = _table(fig, 0.05, 0.87, [0.30, 0.08, 0.08, 0.08], ["Quantity", "Screening", "SPH",
                                                                   "Screening / SPH"],
                       _screening_rows(scr, s), fontsize=8.5, aligns=["left", "right", "right", "right"])
        overall = scr.get("inside_validity")
        outside = _outside_texts(scr)
        verdict = ("Validity: all inputs of the 2D relations inside their experimental ranges" if overall else
                   "Validity: inputs OUTSIDE the experimental ranges: " + (", ".join(outside) or "see next page"))
        y = _paragraphs(fig, 0.05, y - 0.025, [verdict], fontsize=10, width=0.55,
                        color="#1a7f37" if overall else "#b00020")
        meanings = [text for key, text in _SYMBOL_MEANINGS.items()
                    if not overall and any(o.startswith(_VALIDITY_SYMBOLS[key] + " ") for o in outside)]
        if meanings:
            y = _paragraphs(fig, 0.05, y + 0.005, ["; ".join(meanings) + "."], fontsize=8, width=0.55,
                            color="#444444")
        derivation = scr.get("derivation") or {}
        bases = [f"{label}: {text}" for label, text in (
            ("impact speed", derivation.get("impact_speed_basis")), ("distance", scr.get("distance_basis")),
            ("run-up", scr.get("runup_basis")), ("water depth", derivation.get("water_depth_basis")),
            ("slope angle", derivation.get("slope_angle_basis")), ("width", derivation.get("width_basis")))
            if text]
        bases += [str(n) for n in scr.get("notes") or []]
        bases = [_reader_words(b) for b in bases]
        if bases:
            fig.text(0.05, y - 0.015, "How the screening inputs were taken", fontsize=10, weight="bold", va="top")
            _paragraphs(fig, 0.05, y - 0.045, bases, fontsize=8, width=0.55, bullet="• ")
        dims = [[label, fmt(_get(scr, key))] for label, key in (
            ("slide Froude number F", "F"), ("relative slide thickness S", "S"), ("relative slide mass M", "M"),
            ("impulse product parameter P", "P"), ("slide impact angle α (°)", "alpha_deg"),
            ("relative slide density D", "D"), ("relative slide volume V", "V"), ("relative slide width B", "B"))
            if key in scr]
        inputs = scr.get("inputs") or {}
        dims += [[_INPUT_LABELS.get(k) or _label_with_unit(k), fmt(v)] for k, v in inputs.items()
                 if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in _INPUTS_3D_ONLY]
        fig.text(0.66, 0.895, "Screening inputs", fontsize=11, weight="bold", va="top")
        _table(fig, 0.66, 0.87, [0.22, 0.09], ["Parameter", "Value"], dims, fontsize=8, aligns=["left", "right"])
    return draw


def _validity_page(case):
    def draw(fig):
        scr = case.screening
        validity = scr.get("validity") or {}
        vrows, colors = [], []
        # the scenes are 2D cross-sections (per metre of width): the manual's 3D relations are left out
        shown = {k: v for k, v in validity.items() if isinstance(v, dict) and not k.startswith("3d_")}
        for name, v in sorted(shown.items(), key=lambda kv: not _counted(kv[1])):
            lo, hi = (list(v.get("range") or [None, None]) + [None, None])[:2]
            b = _bound_text
            span = (f"{b(lo)} to {b(hi)}" if lo is not None and hi is not None else
                    f"≥ {b(lo)}" if lo is not None else f"≤ {b(hi)}" if hi is not None else "—")
            inside = v.get("inside")
            applies = str(v.get("applies_to", "2d"))
            vrows.append([_validity_name(name), _validity_value(v), span, "inside" if inside else "OUTSIDE",
                          "yes" if _counted(v) else "no", _VALIDITY_GROUPS.get(applies, applies)])
            colors.append(None if inside else ("#b00020" if _counted(v) else "#a15c00"))
        fig.text(0.05, 0.895, "Validity of the empirical relations", fontsize=11, weight="bold", va="top")
        y = _table(fig, 0.05, 0.87, [0.15, 0.05, 0.08, 0.055, 0.065, 0.12],
                   ["Input", "Value", "Range", "Inside?", "Decides?", "Applies to"],
                   vrows, fontsize=7.5, aligns=["left", "right", "right", "left", "left", "left"], row_colors=colors)
        notes = ["Decides?: whether the input's range decides the screening's validity verdict. Red: outside a range "
                 "that decides it; orange: outside a range reported for information. A value outside its range is "
                 "shown in the digits that tell it from the bound."]
        if any(k.startswith("3d_") for k in validity):
            notes.append("The manual's 3D relations (a slide entering a wide basin) do not apply to this 2D "
                         "cross-section and are left out; `landsurge screen SCENE --3d` prints them.")
        _paragraphs(fig, 0.05, y - 0.015, notes, fontsize=7.5, width=0.52, color="#444444")
        x, y = 0.60, 0.895
        refs = scr.get("references") or []
        if refs:
            fig.text(x, y, "References", fontsize=11, weight="bold", va="top")
            y = _paragraphs(fig, x, y - 0.03, [str(r) for r in refs], fontsize=7.5, width=0.37, bullet="• ")
        caveats = scr.get("not_verified") or []
        if caveats:
            fig.text(x, y - 0.015, "Not verified against the sources", fontsize=11, weight="bold", va="top")
            _paragraphs(fig, x, y - 0.045, [str(c) for c in caveats], fontsize=7.5, width=0.37, bullet="• ")
    return draw
