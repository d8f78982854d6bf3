"""The PDF report of one case's result folder (:func:`build_case_report`): ``report.pdf`` in the folder and the
PNG of every figure under ``report/``, from the result files alone (sections whose files are missing are left
out; nothing is rerun and nothing is made up)."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import matplotlib.ticker
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from landsurge.reports.landslide_plots import (SPEED_PERCENTILE, _draw_valley, _ground, colorbar_beside,
                                               run_speed_scale, speed_label)
from landsurge.scenes.schema import Scene
from landsurge.runs.wave_records import PEAK_AT_END_FRACTION, headline_wave_over_slide
from landsurge.reports.animation import write_animation
from landsurge.runs.timing import stage
from landsurge.reports.batch_report import TEXT_FIELDS, _input_text, _same_value
from landsurge.reports.pages import (CONTENT, DENSITY_ERROR_BULK_LIMIT, DENSITY_ERROR_LIMIT, DENSITY_ERROR_TARGET, PAGE,
                                     RC, SLIDE_COLOR, SNAPSHOTS_PER_PAGE, _Graphics, _Pages, _get, _paragraphs,
                                     _paragraphs_height, _pct, _ratio, _table, fmt)
from landsurge.reports.panels import _surface, _valley_limits, draw_particles


from landsurge.reports.case_figures import (_bracketed, _diagnostics_page, _draw_envelope, _draw_gauges,
                                            _draw_surface_xt, density_error_detail)
from landsurge.reports.provenance import _provenance_page
from landsurge.reports.screening_pages import _counted, _outside_texts, _screening_page, _validity_page


# ----------------------------------------------------------------------------- reading a result folder
def _batch_case_inputs(folder: Path):
    """The case id and the inputs its table row set, as a batch writes them into a case folder before the run
    (landsurge.output.files.CASE_INPUTS_FILE); None for a case run on its own or an unreadable file."""
    from landsurge.output.files import CASE_INPUTS_FILE

    path = Path(folder) / CASE_INPUTS_FILE
    try:
        record = json.loads(path.read_text()) if path.is_file() else None
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("case_id") is not None else None


class _Case:
    def __init__(self, folder: Path):
        self.dir = Path(folder)
        self.summary = json.loads((self.dir / "summary.json").read_text())
        self.scene = Scene.model_validate(json.loads((self.dir / "scene.json").read_text()))
        # a batch case is named by its case id (its scene keeps the base scene's name)
        self.batch_inputs = _batch_case_inputs(self.dir)
        self.name = str(self.batch_inputs["case_id"]) if self.batch_inputs else self.scene.name
        self.screening = None
        path = self.dir / "screening.json"
        if path.is_file():
            try:
                self.screening = json.loads(path.read_text())
            except (OSError, ValueError):
                self.screening = None

    def csv(self, name):
        path = self.dir / name
        if not path.is_file():
            return None
        frame = pd.read_csv(path)
        return frame if len(frame) else None

    def snapshots(self):
        folder = self.dir / "snapshots"
        if not folder.is_dir():
            return []
        snaps = []
        for path in folder.glob("t_*.npz"):
            with np.load(path) as data:
                snaps.append({k: data[k] for k in data.files})
        return sorted(snaps, key=lambda d: float(d["time_s"]))

    @property
    def valley(self):
        return self.scene.valley is not None

    @property
    def has_slide(self):
        return self.scene.slide is not None and (self.dir / "slide.csv").is_file()


# ----------------------------------------------------------------------------- case pages
def _key_rows(case):
    s, sc = case.summary, case.screening or {}
    gauge = s.get("max_wave_height_gauge")
    waves = s.get("highest_wave_by_gauge") or {}
    wave = (waves.get(gauge) or {}) if gauge else {}
    # the headline's gauge under the slide's path: its wave is the slide's passage, so the travelling waves'
    # highest (and the screening beside it) gets a row of its own
    over_note = ", over the slide's path" if headline_wave_over_slide(s) else ""
    far = s.get("max_wave_height_beyond_slide_gauge")
    far_wave = (waves.get(far) or {}) if far else {}

    def row(label, key, unit, where, screen_key=None, screen_where=""):
        value = _get(s, key)
        screen = _get(sc, screen_key) if screen_key else None
        ratio = _ratio(screen, value)
        return [label, fmt(value, unit), where, (fmt(screen, unit) + screen_where) if screen_key and case.screening
                else ("n/a" if case.screening is None and screen_key else "—"),
                fmt(ratio, "", 2) if ratio is not None else "—"]

    t = lambda key: fmt(_get(s, key), "s")   # noqa: E731
    rows = [
        row("Maximum slide speed", "max_slide_speed_mps", "m/s", f"at t = {t('time_of_max_slide_speed_s')}"),
        row("Impact speed (front enters the water)", "impact_speed_mps", "m/s", f"at t = {t('impact_time_s')}",
            "impact_speed_mps"),
        row("Slide distance along the ground", "slide_distance_m", "m", "over the run"),
        row("Maximum wave amplitude (crest above still water)", "max_wave_amplitude_m", "m",
            f"at x = {fmt(_get(s, 'x_of_max_wave_amplitude_m'), 'm')}, t = {t('time_of_max_wave_amplitude_s')}",
            "amplitude_max_m", f" at x = {fmt(_get(sc, 'x_of_max_m'), 'm')}" if _get(sc, "x_of_max_m") else ""),
        row("Maximum wave height (one wave: a crest and the trough after it)", "max_wave_height_m", "m",
            (f"at gauge {gauge}{over_note}: crest t = {fmt(wave.get('crest_time_s'), 's')}, trough t = "
             f"{fmt(wave.get('trough_time_s'), 's')}") if gauge else "no crest followed by a trough at a gauge",
            None if over_note else "wave_height_max_m"),
        *([row("Maximum wave height beyond the slide's path", "max_wave_height_beyond_slide_m", "m",
               (f"at gauge {far}: crest t = {fmt(far_wave.get('crest_time_s'), 's')}, trough t = "
                f"{fmt(far_wave.get('trough_time_s'), 's')}") if far else "no gauge beyond the slide's path",
               "wave_height_max_m")] if over_note else []),
        _runup_row(row("Maximum run-up on the far bank", "max_runup_m", "m", f"at t = {t('time_of_max_runup_s')}",
                       "runup_m"), s),
    ]
    speed = _get(s, "max_water_speed_mps")
    if speed is not None:
        rows.append(["Fastest water", fmt(speed, "m/s"),
                     f"at t = {t('time_of_max_water_speed_s')}, x = {fmt(_get(s, 'x_of_max_water_speed_m'), 'm')}; "
                     f"99 % of the water then below {fmt(_get(s, 'water_speed_p99_at_max_mps'), 'm/s')}", "—", "—"])
    return rows


def _runup_row(cells, summary):
    """The run-up row with its status: a value cut off by the end of the modelled bank is shown as a lower bound."""
    status = summary.get("runup_status")
    if status == "overtopped" and _get(summary, "max_runup_m") is not None:
        cells[1] = "≥ " + cells[1]
        cells[2] = "OVERTOPPED: a lower bound (the water went over the modelled bank)"
    elif status == "not_peaked":
        cells[2] += "; still rising at the end of the run"
    return cells


def fastest_water_note(summary) -> str | None:
    """A sentence on the fastest water when it is well above the slide's speed, which a reader will question:
    how fast the bulk of the water moved beside it, and where it was."""
    speed, slide = _get(summary, "max_water_speed_mps"), _get(summary, "max_slide_speed_mps")
    if speed is None or not slide or speed < FAST_WATER_OVER_SLIDE * slide:
        return None
    bulk = _get(summary, "water_speed_p99_at_max_mps")
    return (f"The fastest water, {fmt(speed, 'm/s')} at t = {fmt(_get(summary, 'time_of_max_water_speed_s'), 's')}, "
            f"x = {fmt(_get(summary, 'x_of_max_water_speed_m'), 'm')}, z = {fmt(_get(summary, 'z_of_max_water_speed_m'), 'm')}, "
            f"is {speed / slide:.1f} times the slide's largest speed ({fmt(slide, 'm/s')}): a thin jet (splash where "
            f"the slide meets the water or the bed, or the tip of a run-up tongue), not the wave: 99 % of the water "
            f"moved below {fmt(bulk, 'm/s')} at that moment.")


def overtopping_warning(summary) -> str | None:
    """The red line for a run-up cut off by the end of the modelled far bank (runup_status 'overtopped')."""
    if summary.get("runup_status") != "overtopped":
        return None
    beyond = summary.get("fluid_particles_beyond_far_bank_max") or 0
    over = (f"; up to {beyond} water particle(s) beyond the profile's last point, up to z = "
            f"{fmt(_get(summary, 'max_z_beyond_far_bank_m'), 'm')}") if beyond else ""
    return (f"RUN-UP CUT OFF BY THE END OF THE MODEL: the water reached the top of the modelled far bank (its crest "
            f"at x = {fmt(_get(summary, 'far_bank_crest_x_m'), 'm')}, "
            f"{fmt(_get(summary, 'far_bank_crest_above_level_m'), 'm')} above the still water) at t = "
            f"{fmt(_get(summary, 'overtopping_first_time_s'), 's')}{over}. The maximum run-up "
            f"{fmt(_get(summary, 'max_runup_m'), 'm')} is only a lower bound: extend the far bank (valley.profile_m) "
            f"above the run-up and rerun")


# the fastest water is explained on the summary page when it is this many times the slide's largest speed
FAST_WATER_OVER_SLIDE = 2.0


def _field_le(field):
    """The upper bound (le) of a pydantic field, or None."""
    for item in field.metadata:
        if getattr(item, "le", None) is not None:
            return float(item.le)
    return None


def sound_speed_advice(scene, summary, err) -> str:
    """How far to raise the sound speed to bring a density error ``err`` to DENSITY_ERROR_TARGET, on the
    first-order (water-hammer) scaling d rho / rho ~ v / c0, which the Zhou dam break's impacts followed or beat
    (docs/validation.md, Impact density errors and the sound speed).  Names the setting that gives it: the
    rule's coefficient (c0 = sqrt(k g H), so k scales as c0^2) or the explicit c0."""
    factor = err / DENSITY_ERROR_TARGET
    c0 = _get(summary, "c0_mps")
    text = f"raise the sound speed about {factor:.2f} times"
    eos = scene.solver.eos
    if c0:
        target = factor * c0
        text += f", to {fmt(target, 'm/s')}"
        fields = type(eos).model_fields
        c0_max = _field_le(fields["c0_mps"])
        k_max = _field_le(fields["sound_speed_coefficient"])
        if eos.sound_speed_rule == "explicit" and (c0_max is None or target <= c0_max):
            text += f" (solver.eos.c0_mps = {target:.4g})"
        elif eos.sound_speed_rule != "explicit":
            rule = _get(summary, "c0_rule_mps") or c0
            k = eos.sound_speed_coefficient * (target / rule) ** 2
            text += f" (solver.eos.sound_speed_coefficient = {k:.0f}" + (
                f", above the {k_max:g} a scene allows)" if k_max is not None and k > k_max else ")")
        else:
            text += f" (above the {c0_max:g} m/s that solver.eos.c0_mps allows)"
    return (text + f", which takes {factor:.2f} times as long and should bring it to about "
            f"{_pct(DENSITY_ERROR_TARGET)}: impact errors fell at least as 1/c0 in the Zhou validation (not always at a "
            "sharp corner the water leaves: docs/accuracy.md); a finer spacing does not lower it")


def _warnings(case):
    s, out = case.summary, []
    cut = overtopping_warning(s)  # shown in red under the key results table
    if s.get("status") != "ok":
        out.append(f"Run status is not ok: {s.get('status')}")
    n_in = s.get("fluid_particles_inside_slide") or 0
    if n_in > 0:
        when = _get(s, "first_time_fluid_inside_slide_s")
        out.append(f"{n_in} water particle(s) found inside the slide" + (f" (first at t = {fmt(when, 's')})"
                                                                          if when is not None else ""))
    n_below = s.get("fluid_particles_below_ground") or 0
    if n_below > 0:
        when = _get(s, "first_time_fluid_below_ground_s")
        out.append(f"{n_below} water particle(s) found below the ground" + (f" (first at t = {fmt(when, 's')})"
                                                                             if when is not None else ""))
    err = _get(s, "max_density_error")
    if err is not None and err > DENSITY_ERROR_LIMIT:
        out.append(f"Maximum density error {_pct(err)}{_bracketed(density_error_detail(s))} exceeds "
                   f"{_pct(DENSITY_ERROR_LIMIT, 1)} (the bound the default preset is validated to); "
                   + sound_speed_advice(case.scene, s, err))
    bulk = _get(s, "density_error_p99_max")
    if bulk is not None and bulk > DENSITY_ERROR_BULK_LIMIT:
        out.append(f"1 % of the water is compressed or stretched by more than {_pct(bulk)} at some output, above the "
                   f"{_pct(DENSITY_ERROR_BULK_LIMIT, 1)} of weakly compressible water (sound speed >= 10 x the "
                   "fastest flow); raise the sound speed")
    capped = s.get("dt_capped_steps") or 0
    if capped > 0:
        out.append(f"The requested time step was above the stable limit in {capped} of {s.get('n_steps', '?')} steps; "
                   f"those steps used the stable step (largest taken {fmt(_get(s, 'dt_max_s'), 's')})")
    held = s.get("piston_held_steps") or 0
    if held > 0:
        out.append(f"The absorbing piston stood at a travel limit in {held} steps (a fixed wall there, which reflects): "
                   "lengthen valley.absorbing_end.damping_length_m, the flat bed it runs on")
    if headline_wave_over_slide(s):
        gauge = s["max_wave_height_gauge"]
        far, far_h = s.get("max_wave_height_beyond_slide_gauge"), _get(s, "max_wave_height_beyond_slide_m")
        out.append(f"The largest wave height, {fmt(_get(s, 'max_wave_height_m'), 'm')} at gauge {gauge}, is at a gauge "
                   "the slide passes under: its crest and trough are the water the slide pushes ahead and draws down "
                   "as it passes, not a wave that travels; "
                   + (f"beyond the slide's path the highest wave is {fmt(far_h, 'm')} at gauge {far}" if far else
                      "no gauge beyond the slide's path recorded a whole wave (a crest and the trough after it): "
                      "add one farther out or run longer"))
    removed = s.get("fluid_particles_removed") or 0
    if removed > 0:
        out.append(f"{removed} water particle(s) left the domain and were removed")
    t_run = _get(s, "simulated_time_s")
    for key, what in (("time_of_max_runup_s", "maximum run-up"), ("time_of_max_wave_amplitude_s",
                                                                  "maximum wave amplitude")):
        if key == "time_of_max_runup_s" and (cut or s.get("runup_status") not in (None, "not_peaked")):
            continue  # cut off by the model's end (said under the key results), or its status says it peaked
        when = _get(s, key)
        if when is not None and t_run and when >= (1.0 - PEAK_AT_END_FRACTION) * t_run:
            out.append(f"The {what} occurs at t = {fmt(when, 's')}, in the last {_pct(PEAK_AT_END_FRACTION, 1)} "
                       f"of the run (t_end = {fmt(t_run, 's')}): it may not have peaked; run longer")
    if case.valley and case.scene.valley.absorbing_end is not None:
        e = case.scene.valley.absorbing_end
        how = (f"an absorbing piston{' and a damping zone' if e.damped else ''}, no results beyond "
               f"x = {fmt(e.damping_start_x_m, 'm')}" if e.active else f"damping from x = {fmt(e.damping_start_x_m, 'm')}")
        out.append(f"The valley is modelled only up to x = {fmt(e.x_m, 'm')} (absorbing end: {how}): the far bank and "
                   "its run-up are not modelled")
    if case.valley and case.scene.slide is not None:
        if case.screening is None:
            out.append("Empirical screening not available (no screening.json in the result folder)")
        elif not case.screening.get("inside_validity", True):
            outside = [k for k, v in (case.screening.get("validity") or {}).items()
                       if isinstance(v, dict) and _counted(v) and not v.get("inside", True)]
            out.append("Screening inputs outside the empirical formulas' validity range: "
                       + (", ".join(_outside_texts(case.screening)) if outside else "see the screening page"))
    return out


def _resolution_line(case):
    s = case.summary
    dx = _get(s, "dx_m") or case.scene.resolution.dx_m
    ratio = _get(s, "water_depth_over_dx") or case.scene.water_depth_m / dx
    return (f"Resolution: dx = {fmt(dx, 'm')}, H/dx = {fmt(ratio)}, {s.get('n_fluid_particles', 'n/a')} water "
            f"particles ({s.get('n_wall_particles', 'n/a')} wall), {s.get('n_steps', 'n/a')} time steps to "
            f"t = {fmt(_get(s, 'simulated_time_s'), 's')}{_stop_clause(s)}; run time {fmt(_get(s, 'run_time_s'), 's')}, "
            f"compile time {fmt(_get(s, 'compile_time_s'), 's')}.")


# the warnings on the summary page: the largest type from these that fits above the footer; below the smallest
# they go on a page of their own
WARNING_SIZES = (10.0, 9.0, 8.0, 7.0)
WARNINGS_BOTTOM = 0.06  # the footer's rule is at 0.045


def _warnings_page(warnings):
    def draw(fig):
        _paragraphs(fig, 0.06, 0.87, warnings, fontsize=10.0, width=0.88, color="#b00020", bullet="• ")
    return draw


def _case_title_lines(case):
    """The lines under a case report's title, as (text, font size): the description; for a batch case with the
    scene's name and the table row before it, and then, smaller, the inputs that row changed from the base
    scene with the base values."""
    description = case.scene.description or "(no description)"
    record = case.batch_inputs
    if not record:
        return [(description, 11)]
    varied = [f"{item.get('path')} = {_input_text(item.get('value'))} (base {_input_text(item.get('base_value'))})"
              for item in record.get("inputs") or []
              if isinstance(item, dict) and item.get("path") not in TEXT_FIELDS
              and not _same_value(item.get("value"), item.get("base_value"))]
    row = f", row {record['row']}" if record.get("row") is not None else ""
    table = Path(str(record["table"])).name if record.get("table") else "the case table"
    return [(f"Scene {case.scene.name} (batch table {table}{row}): {description}", 11),
            ("Varied inputs: " + ("; ".join(varied) if varied else "none (the base scene's values)"), 9.5)]


def _title_page(case):
    """The summary page's draw(fig); its ``warnings_page`` attribute is the draw of a page for the warnings
    when they do not fit on it (else None): the caller adds that page next."""
    warnings = _warnings(case)

    def body(fig, accuracy_size, tight=0):
        """The page above the warnings; ``tight`` 1: smaller gaps and type, to keep the warnings on it; 2: smaller
        still, without the resolution line (the inputs page's "Resolution and time" table holds it)."""
        s = case.summary
        fig.text(0.05, 0.87, case.name, fontsize=22, weight="bold", va="top")
        y = 0.815
        for line, size in _case_title_lines(case):
            y = _paragraphs(fig, 0.05, y, [line], fontsize=size, width=0.9)
        ok = s.get("status") == "ok"
        fig.text(0.05, y - 0.005, f"Status: {s.get('status')}", fontsize=11, va="top", weight="bold",
                 color="#1a7f37" if ok else "#b00020")
        y -= 0.035 if tight > 1 else 0.04 if tight else 0.05
        if case.valley and case.scene.slide is not None:
            fig.text(0.05, y, "Key results (SPH) and the empirical screening", fontsize=12, weight="bold",
                     va="top")
            widths = [0.33, 0.09, 0.25, 0.13, 0.12] if tight else [0.30, 0.11, 0.20, 0.17, 0.12]
            y = _table(fig, 0.05, y - 0.03, widths, ["Quantity", "SPH", "when / where", "Screening",
                                                     "Screening / SPH"],
                       _key_rows(case), fontsize=8.5 if tight > 1 else 9.0 if tight else 9.5,
                       aligns=["left", "right", "left", "right", "right"])
            cut = overtopping_warning(s)
            if cut:  # in red under the table it qualifies, whatever else the warnings hold
                y = _paragraphs(fig, 0.05, y - 0.01, [cut], fontsize=9.5, width=0.9, color="#b00020")
            notes = [note for note in (fastest_water_note(s),) if note]
            if case.screening is not None:
                notes.append(
                    "Screening: the empirical relations for landslide impulse waves (screening.json; its impact "
                    "speed is the energy-line speed of the slide's centroid at the water level). Screening / SPH "
                    "divides the screening value by the SPH one; the screening pages give the bases and the "
                    "validity ranges.")
            if notes:
                y = _paragraphs(fig, 0.05, y - 0.01, notes, fontsize=7.5 if tight > 1 else 8, width=0.9,
                                color="#444444")
        else:
            fig.text(0.05, y, "Key results", fontsize=12, weight="bold", va="top")
            rows = _tank_key_rows(case)
            y = _table(fig, 0.05, y - 0.03, [0.35, 0.2, 0.35], ["Quantity", "value", "note"], rows,
                       fontsize=9.5, aligns=["left", "right", "left"])
        from landsurge.scenes.fidelity import accuracy_lines

        screening_only = case.scene.resolution.fidelity == "screening"
        if not screening_only and tight < 2:
            y = _paragraphs(fig, 0.05, y - (0.015 if tight else 0.025), [_resolution_line(case)],
                            fontsize=9 if tight else 10, width=0.92 if tight else 0.9)
        y = _paragraphs(fig, 0.05, y - 0.01, accuracy_lines(case.scene, s), fontsize=accuracy_size, width=0.9,
                        color="#333333")
        return y

    # the warnings stay on this page while they fit in readable type (WARNING_SIZES): in the largest type that
    # fits under the page as it is, or under the accuracy lines in 7 pt, or under a tighter page (smaller gaps,
    # the tables in smaller type, then without the resolution line); only beyond that a page of their own
    accuracy_size, size, tight = 8.0, None, 0
    if warnings:
        layouts = [(8.0, 0), (7.0, 0), (7.0, 1), (7.0, 2)]
        tops = [body(Figure(figsize=PAGE), acc, tight_) - 0.045 for acc, tight_ in layouts]
        # first the warnings in 8 pt or more with the resolution line, then without it, then in the smallest type
        readable = [z for z in WARNING_SIZES if z >= 8.0]
        order = ([(z, k) for z in readable for k in range(3)] + [(z, 3) for z in readable]
                 + [(z, k) for z in WARNING_SIZES if z < 8.0 for k in range(4)])
        for candidate, k in order:
            if tops[k] - _paragraphs_height(warnings, width=0.88, fontsize=candidate) >= WARNINGS_BOTTOM:
                (accuracy_size, tight), size = layouts[k], candidate
                break
        else:  # on a page of their own: the line that says so must fit too
            accuracy_size, tight = layouts[-1]
    elif body(Figure(figsize=PAGE), accuracy_size) - 0.04 < WARNINGS_BOTTOM:   # 'Warnings: none' must fit
        accuracy_size, tight = 7.0, 2

    def draw(fig):
        y = body(fig, accuracy_size, tight)
        if warnings and size is None:
            fig.text(0.05, y - 0.012, f"Warnings ({len(warnings)}): on the next page", fontsize=12,
                     weight="bold", va="top", color="#b00020")
            return
        fig.text(0.05, y - 0.012, "Warnings" if warnings else "Warnings: none", fontsize=12, weight="bold",
                 va="top", color="#b00020" if warnings else "#1a7f37")
        if warnings:
            _paragraphs(fig, 0.06, y - 0.045, warnings, fontsize=size, width=0.88, color="#b00020", bullet="• ")

    draw.warnings_page = _warnings_page(warnings) if warnings and size is None else None
    return draw


def _ended_note(s) -> str:
    """After the end time of a run that stops when its answer is known: where it ended, and whether the answer
    was known there (summary.json's stop_reason gives the criteria)."""
    if s.get("stop") != "answer_known":
        return ""
    if s.get("answer_known"):
        return f", answer at {fmt(_get(s, 'simulated_time_s'), 's')}"
    return ", answer not known"


def _stop_clause(s) -> str:
    """Why the run ended where it did, for a run that stops when its answer is known (time.stop: answer_known);
    the inputs page's resolution table gives the whole reason."""
    if s.get("stop") != "answer_known":
        return ""
    if s.get("answer_known"):
        return ", where its answer was known (time.stop: answer_known)"
    return ", its end time, before its answer was known (time.stop: answer_known)"


def _tank_key_rows(case):
    s = case.summary
    rows = [["Water particles", str(s.get("n_fluid_particles", "n/a")), f"{s.get('n_wall_particles', 'n/a')} "
             "wall particles"],
            ["Simulated time", fmt(_get(s, "simulated_time_s"), "s"), f"{s.get('n_steps', 'n/a')} time steps"],
            ["Maximum density error", _pct(_get(s, "max_density_error")),
             ": ".join(filter(None, ["largest |rho/rho0 - 1|", density_error_detail(s)]))],
            ["Energy rise", _pct(_get(s, "energy_rise")), "largest rise of the total energy over its start"],
            ["Final maximum speed", fmt(_get(s, "final_max_speed_mps"), "m/s"), ""]]
    ts = case.csv("timeseries.csv")
    if ts is not None:
        for col in ts.columns[1:]:
            v = ts[col].to_numpy(dtype=float)
            if np.isfinite(v).any():
                k = int(np.nanargmax(np.abs(v)))
                unit = col.rsplit("_", 1)[-1] if "_" in col else ""
                rows.append([f"Probe {col.rsplit('_', 1)[0]}: largest |value|", fmt(v[k], unit),
                             f"at t = {fmt(ts['time_s'].iloc[k], 's')}"])
    return rows


def _input_rows(case):
    sc, s = case.scene, case.summary
    rows = []
    if sc.valley is not None:
        v = sc.valley
        rows += [["Valley profile (x, z)", ", ".join(f"({fmt(x)}, {fmt(z)})" for x, z in v.profile_m) + " m"],
                 ["Water level / depth H", f"{fmt(v.water_level_m, 'm')} / {fmt(sc.water_depth_m, 'm')}"],
                 ["Corner radius of the profile", fmt(v.corner_radius_m, "m")]]
        if v.absorbing_end is not None:
            e = v.absorbing_end
            if e.active:
                travel = ""
                if s.get("piston_travel_in_m") is not None:
                    travel = (f" (its face travelled {fmt(s['piston_travel_in_m'], 'm')} to "
                              f"+{fmt(s['piston_travel_out_m'], 'm')})")
                end_text = (f"absorbing piston at x = {fmt(e.x_m, 'm')}{travel}"
                            + (f", damping zone from x = {fmt(e.damping_start_x_m, 'm')}" if e.damped else
                               f", gauges and amplitude before x = {fmt(e.damping_start_x_m, 'm')}"))
            else:
                end_text = f"end wall at x = {fmt(e.x_m, 'm')}, damping zone from x = {fmt(e.damping_start_x_m, 'm')}"
            rows.append(["Absorbing end (the far part is not modelled)", end_text + "; no run-up on the far bank"])
    if sc.tank is not None:
        rows += [["Tank length × height", f"{fmt(sc.tank.length_m, 'm')} × {fmt(sc.tank.height_m, 'm')}"
                  + (", open top" if sc.tank.open_top else ", closed")]]
        for k, b in enumerate(sc.water.blocks, 1):
            rows.append([f"Water block {k}", f"x {fmt(b.x_min_m)} to {fmt(b.x_max_m)} m, "
                                             f"z {fmt(b.y_min_m)} to {fmt(b.y_max_m)} m"])
    if sc.slide is not None:
        sl = sc.slide
        size = (f"{fmt(sl.length_m, 'm')} × {fmt(sl.thickness_m, 'm')}" if sl.length_m else
                f"polygon of {len(sl.vertices_m or [])} vertices")
        friction = (f"{fmt(sl.friction_angle_deg)}° (μ = {fmt(sl.mu)})" if sl.friction_coefficient is None
                    else f"μ = {fmt(sl.mu)}")
        rows += [["Slide", f"{sl.kind}, {sl.mode}, {sl.shape} {size}"],
                 ["Slide density / mass", f"{fmt(sl.density_kgm3, 'kg/m³')} / "
                                          f"{fmt(_get(s, 'slide_mass_kg_per_m'), 'kg per m')}"],
                 ["Friction angle", friction],
                 ["Drag / added-mass coefficient", f"{fmt(sl.drag_coefficient)} / {fmt(sl.added_mass_coefficient)}"],
                 ["Start (rear, along the ground) / speed", f"{fmt(sl.start_s_m, 'm')} / "
                                                           f"{fmt(sl.initial_speed_mps, 'm/s')}"]]
    if sc.gauges:
        rows.append(["Wave gauges", ", ".join(f"{g.name} x = {fmt(g.x_m)}" for g in sc.gauges) + " m"])
    if sc.probes:
        rows.append(["Probes", ", ".join(f"{p.name} ({p.kind})" for p in sc.probes)])
    rows.append(["Water density / gravity",
                 f"{fmt(sc.water.density_kgm3, 'kg/m³')} / {fmt(sc.gravity_mps2, 'm/s²')}"])
    return rows


def _resolution_rows(case):
    sc, s = case.scene, case.summary
    dx = sc.resolution.dx_m
    rows = [["Particle spacing dx / h", f"{fmt(dx, 'm')} / {fmt(_get(s, 'h_m'), 'm')}"],
             ["Water particles / wall particles", f"{s.get('n_fluid_particles', 'n/a')} / "
                                                  f"{s.get('n_wall_particles', 'n/a')}"],
             ["End time / output interval", f"{fmt(sc.time.t_end_s, 's')}{_ended_note(s)} / "
                                             f"{fmt(sc.time.output_interval_s, 's')}"]]
    rows.append(["Time step taken", f"{fmt(_get(s, 'dt_min_s'), 's')} to {fmt(_get(s, 'dt_max_s'), 's')}"])
    if sc.output.snapshot_times_s:
        rows.append(["Snapshot times", ", ".join(fmt(t) for t in sc.output.snapshot_times_s) + " s"])
    return rows


def _solver_rows(case):
    solver = case.summary.get("solver") or case.scene.solver.model_dump(mode="json")
    s = case.summary
    k, vis, eos = solver.get("kernel", {}), solver.get("viscosity", {}), solver.get("eos", {})
    walls, dd = solver.get("walls", {}), solver.get("density_diffusion", {})
    integ, reinit = solver.get("integrator", {}), solver.get("density_reinit", {})
    rows = [["Preset", str(s.get("preset", case.scene.preset))],
            ["Kernel", f"{k.get('name')}, h/dx = {fmt(k.get('h_over_dx'))}"],
            ["Lattice", str(solver.get("lattice"))],
            ["Viscosity", f"{vis.get('name')}, α = {fmt(vis.get('alpha'))}, ν = {fmt(vis.get('nu_m2s'), 'm²/s')}"]]
    if eos.get("sound_speed_rule") == "explicit":
        c0 = f"c0 = {fmt(eos.get('c0_mps'), 'm/s')} (given)"
    else:
        c0 = f"c0 = √({fmt(eos.get('sound_speed_coefficient'))} g H) = {fmt(_get(s, 'c0_mps'), 'm/s')}"
    rows += [["Equation of state", f"Tait, γ = {fmt(eos.get('gamma'))}, {c0}"],
             ["Walls", f"{walls.get('name')}, {walls.get('slip')}, pressure clamp "
                       f"{'on' if walls.get('pressure_clamp') else 'off'}, viscosity factor "
                       f"{fmt(walls.get('viscosity_factor'))}"],
             ["Density diffusion", f"{dd.get('name')}, δ = {fmt(dd.get('delta'))}"],
             ["Density re-initialisation", str(reinit.get("name")) + (
                 f", every {reinit.get('every_steps')} steps" if reinit.get("name") not in (None, "none") else "")],
             ["XSPH", f"ε = {fmt((solver.get('xsph') or {}).get('epsilon'))}"],
             ["Integrator", f"{integ.get('name')}, CFL = {fmt(integ.get('cfl'))}, "
                            f"dt max = {fmt(integ.get('dt_max_s'), 's')}"
                            + (f", dt fixed = {fmt(integ.get('dt_fixed_s'), 's')}" if integ.get("dt_fixed_s") else "")]]
    return rows


def _draw_scene(case):
    sc = case.scene

    def draw(c):
        gs = c.add_gridspec(1, 1, left=0.07, right=0.98, bottom=0.16, top=0.92)
        ax = c.add_subplot(gs[0])
        if sc.valley is not None:
            path, gx, gz = _ground(sc)
            _draw_valley(ax, sc, gx, gz)
            if sc.slide is not None:
                from landsurge.scenes.slide import make_body

                body = make_body(sc, path)
                ox, oz = body.outline(sc.slide.start_s_m, 8)
                ax.fill(ox, oz, color=SLIDE_COLOR, alpha=0.85, lw=0.6, ec="k", label="slide at t = 0")
            xl, zl = _valley_limits(sc)
            for g in sc.gauges:
                ax.axvline(g.x_m, color="tab:red", lw=0.8, ls=":")
                ax.text(g.x_m, zl[1], f" {g.name}", color="tab:red", fontsize=8, ha="left", va="top")
            ax.set_xlim(*xl)
            ax.set_ylim(*zl)
            ax.text(0.01, 0.03, f"still water z = {fmt(sc.valley.water_level_m, 'm')}", transform=ax.transAxes,
                    fontsize=8, color="#3b78b5")
            if sc.slide is not None:
                ax.legend(loc="upper right", fontsize=8)
        else:
            t = sc.tank
            ax.add_patch(Rectangle((0, 0), t.length_m, t.height_m, fill=False, ec="k", lw=1.5))
            for b in sc.water.blocks:
                ax.add_patch(Rectangle((b.x_min_m, b.y_min_m), b.x_max_m - b.x_min_m, b.y_max_m - b.y_min_m,
                                       color="#a9cbe8", lw=0))
            for p in sc.probes:
                if p.kind == "pressure":
                    ax.plot(p.x_m, p.y_m, "o", color="tab:red")
                    ax.annotate(p.name, (p.x_m, p.y_m), xytext=(4, 4), textcoords="offset points", fontsize=8)
                elif p.kind == "elevation":
                    ax.axvline(p.x_m, color="tab:red", ls=":", lw=0.8)
                    ax.text(p.x_m, t.height_m, p.name, fontsize=8, color="tab:red", ha="center", va="bottom")
            ax.set_xlim(-0.03 * t.length_m, 1.03 * t.length_m)
            ax.set_ylim(-0.03 * t.height_m, 1.08 * t.height_m)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(f"{sc.name}: the scene at t = 0, to scale" + (" (red: wave gauges)" if sc.gauges else ""),
                     fontsize=10, loc="left")
    return draw


def _inputs_page(case, graphics):
    def draw(fig):
        top = 0.585
        graphics.place(fig, (0.05, top + 0.01, 0.97, 0.91), _draw_scene(case), "scene.png")
        fig.text(0.05, top, "Inputs", fontsize=11, weight="bold", va="top")
        widths = [0.165, 0.275]
        y_left = _table(fig, 0.05, top - 0.03, widths, ["Parameter", "Value"], _input_rows(case), fontsize=8)
        fig.text(0.53, top, "Solver settings", fontsize=11, weight="bold", va="top")
        y_right = _table(fig, 0.53, top - 0.03, widths, ["Setting", "Value"], _solver_rows(case), fontsize=8)
        x0, y0 = (0.05, y_left) if y_left >= y_right else (0.53, y_right)
        fig.text(x0, y0 - 0.015, "Resolution and time", fontsize=11, weight="bold", va="top")
        _table(fig, x0, y0 - 0.045, widths, ["Item", "Value"], _resolution_rows(case), fontsize=8)
    return draw


def _draw_slide(case):
    sl = case.csv("slide.csv")
    s = case.summary

    def draw(c):
        gs = c.add_gridspec(3, 1, left=0.08, right=0.98, bottom=0.08, top=0.97, hspace=0.12)
        t = sl["time_s"].to_numpy()
        series = [("a_mps2", "acceleration a (m/s²)", "tab:purple"), ("v_mps", "velocity v (m/s)", "tab:blue"),
                  ("s_m", "distance s along the ground (m)", "tab:green")]
        axes = []
        t_imp = _get(s, "impact_time_s")
        for k, (col, label, color) in enumerate(series):
            ax = c.add_subplot(gs[k], sharex=axes[0] if axes else None)
            ax.plot(t, sl[col], color=color, lw=1.4)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if t_imp is not None:
                ax.axvline(t_imp, color="#3b78b5", ls="--", lw=0.9)
            if k < 2:
                ax.tick_params(labelbottom=False)
            axes.append(ax)
        if t_imp is not None:
            axes[0].text(t_imp, 0.96, f"  front enters the water, t = {fmt(t_imp, 's')}",
                         transform=axes[0].get_xaxis_transform(), fontsize=8.5, color="#3b78b5", va="top")
        vmax, tv = _get(s, "max_slide_speed_mps"), _get(s, "time_of_max_slide_speed_s")
        if vmax is not None and tv is not None:
            axes[1].plot(tv, vmax, "v", color="tab:red")
            axes[1].text(0.01, 0.93, f"maximum speed {fmt(vmax, 'm/s')} at t = {fmt(tv, 's')} (red mark)",
                         transform=axes[1].transAxes, fontsize=8.5, color="tab:red", va="top")
        dist = _get(s, "slide_distance_m")
        if dist is not None:
            axes[2].text(0.01, 0.93, f"slide distance {fmt(dist, 'm')}", transform=axes[2].transAxes,
                         fontsize=8.5, color="tab:green", va="top")
        axes[2].set_xlabel("time t (s)")
        axes[2].set_xlim(t[0], t[-1])
    return draw


def snapshot_page_split(n: int, per_page: int = SNAPSHOTS_PER_PAGE) -> list[int]:
    """How many of ``n`` snapshots each page holds: as few pages as ``per_page`` allows, the snapshots spread
    evenly over them (the fuller pages first), so that no page holds a lone snapshot unless there is only one:
    7 -> 3, 2, 2; 4 -> 2, 2; 10 -> 3, 3, 2, 2."""
    if n <= 0:
        return []
    pages = -(-n // max(per_page, 1))
    base, extra = divmod(n, pages)
    return [base + 1] * extra + [base] * (pages - extra)


def _snapshot_pages(case, graphics, snaps, note=""):
    sc = case.scene
    spacing = float(_get(case.summary, "dx_m") or sc.resolution.dx_m)
    lines = [_surface(d, spacing) for d in snaps]
    # one speed scale for every snapshot and every animation frame (landslide_plots.water_speed_scale)
    vmax = run_speed_scale(case.dir)
    ztop = [float(np.max(np.asarray(d["z"])[np.asarray(d["kind"]) == 0])) for d in snaps
            if (np.asarray(d["kind"]) == 0).any()]
    pages = []
    counts = snapshot_page_split(len(snaps))
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(int)
    for page, (p0, count) in enumerate(zip(starts[:-1], counts), start=1):
        idx = list(range(p0, p0 + count))

        def draw_graphic(c, idx=idx):
            rows = SNAPSHOTS_PER_PAGE
            gs = c.add_gridspec(rows, 1, left=0.06, right=0.88, bottom=0.07, top=0.97, hspace=0.35)
            sc_art, axes = None, []
            for r, k in enumerate(idx):
                ax = c.add_subplot(gs[r, 0])
                sc_art = draw_particles(ax, snaps[k], lines=lines[k], vmax=vmax, scene=sc if sc.valley else None,
                                        light=True, spacing=spacing,
                                        limits=_valley_limits(sc, ztop) if sc.valley is not None else None)
                ax.set_title(f"t = {float(snaps[k]['time_s']):.2f} s", fontsize=10, loc="left")
                axes.append(ax)
            if sc_art is not None:
                colorbar_beside(c, axes, sc_art, label=speed_label(vmax))

        def draw(fig, draw_graphic=draw_graphic, page=page):
            _paragraphs(fig, 0.05, 0.905, [
                "Water particles coloured by speed on one scale for every snapshot and the animation (0 to "
                f"{fmt(vmax, 'm/s')}, the {SPEED_PERCENTILE:g}th percentile of the water speeds of all snapshots "
                "and frames; faster water has the top colour), the free surface (dark line: the 0.5 level of the "
                "SPH colour field), the slide (brown) and the ground, to scale. " + note],
                fontsize=8.5, width=0.92, color="#333333")
            graphics.place(fig, (0.05, 0.075, 0.97, 0.84), draw_graphic, f"snapshots_{page}.png")
        pages.append(draw)
    return pages


def _probe_png_pages(case):
    pngs = sorted(case.dir.glob("probe_*.png"))
    pages = []
    for k in range(0, len(pngs), 2):
        group = pngs[k:k + 2]

        def draw(fig, group=group):
            import matplotlib.image as mpimg

            width = 0.45 if len(group) > 1 else 0.75
            for j, path in enumerate(group):
                left = 0.05 + j * 0.47 if len(group) > 1 else 0.125
                ax = fig.add_axes((left, 0.09, width, 0.78))
                ax.imshow(mpimg.imread(path))
                ax.set_axis_off()
                ax.set_title(f"{path.name} (probe figure of the run)", fontsize=8, color="#555555")
        pages.append(draw)
    return pages


def _draw_probes_native(ts):
    cols = list(ts.columns[1:])

    def draw(c):
        gs = c.add_gridspec(len(cols), 1, left=0.08, right=0.98, bottom=0.08, top=0.96, hspace=0.35)
        for k, col in enumerate(cols):
            ax = c.add_subplot(gs[k])
            ax.plot(ts["time_s"], ts[col], lw=1.2)
            unit = col.rsplit("_", 1)[-1]
            ax.set_ylabel(f"{col.rsplit('_', 1)[0]} ({unit})")
            ax.grid(alpha=0.3)
        c.axes[-1].set_xlabel("time t (s)")
    return draw


# ----------------------------------------------------------------------------- case report
def build_case_report(result_dir, *, animation: bool = True, clock=None) -> Path:
    """Write result_dir/report.pdf (its figures also as PNGs under result_dir/report/) and, from frames.npz,
    the particle animation. Built from the result files alone. Returns the PDF's path.  ``clock``: a
    :class:`landsurge.runs.timing.StageClock` that receives the animation's time."""
    case = _Case(Path(result_dir))
    folder = case.dir / "report"
    folder.mkdir(exist_ok=True)
    graphics = _Graphics(folder)
    anim = None
    anim_note = "no animation: the result folder has no frames.npz"
    if animation and (case.dir / "frames.npz").is_file():
        with stage(clock, "animation"):
            anim = write_animation(case.dir)
        anim_note = f"animation of the particles: {anim.name}" if anim else "no animation: frames.npz is empty"
    elif (case.dir / "frames.npz").is_file():   # not rebuilt this time: name the one a run made, if any
        made = [p.name for p in (case.dir / "animation.mp4", case.dir / "animation.gif") if p.is_file()]
        anim_note = (f"animation of the particles: {made[0]}" if made else
                     "animation not made (report built without it; `landsurge report DIR` makes it)")
    kind = "landsurge case report"
    pages = _Pages(case.name, kind)
    with matplotlib.rc_context(RC):
        title = _title_page(case)
        pages.add(f"{case.name}: summary", title)
        if title.warnings_page is not None:
            pages.add(f"{case.name}: warnings", title.warnings_page)
        pages.add("Scene and inputs", _inputs_page(case, graphics))
        if case.valley:
            if case.has_slide and case.csv("slide.csv") is not None:
                pages.add("Slide motion: acceleration, velocity and distance",
                          lambda fig: graphics.place(fig, CONTENT, _draw_slide(case), "slide_motion.png"))
            snaps = case.snapshots()
            snap_pages = _snapshot_pages(case, graphics, snaps, anim_note[0].upper() + anim_note[1:] + ".") \
                if snaps else []
            for k, draw in enumerate(snap_pages, 1):
                pages.add(f"Wave snapshots ({k} of {len(snap_pages)})", draw)
            ts = case.csv("timeseries.csv")
            if ts is not None and len(ts.columns) > 1:
                pages.add("Wave gauges and run-up",
                          lambda fig: graphics.place(fig, CONTENT, _draw_gauges(case), "gauges_runup.png"))
            if case.csv("envelope.csv") is not None:
                pages.add("Maximum-elevation envelope along the valley",
                          lambda fig: graphics.place(fig, CONTENT, _draw_envelope(case), "envelope.png"))
            if (case.dir / "surface.npz").is_file():
                with np.load(case.dir / "surface.npz") as npz:
                    surf = {k: npz[k] for k in npz.files}
                if np.asarray(surf["z_m"]).size:
                    pages.add("Water surface in space and time",
                              lambda fig: graphics.place(fig, CONTENT, _draw_surface_xt(case, surf),
                                                         "surface_xt.png"))
        else:
            probe_pages = _probe_png_pages(case)
            for k, draw in enumerate(probe_pages, 1):
                pages.add(f"Probes ({k} of {len(probe_pages)})", draw)
            ts = case.csv("timeseries.csv")
            if not probe_pages and ts is not None and len(ts.columns) > 1:
                pages.add("Probes", lambda fig: graphics.place(fig, CONTENT, _draw_probes_native(ts), "probes.png"))
        diag = case.csv("diagnostics.csv")
        if diag is not None:
            pages.add("Solver diagnostics", _diagnostics_page(case, graphics, diag))
        if case.valley and case.scene.slide is not None:
            pages.add("Empirical screening" if case.summary.get("fidelity") == "screening" else
                      "Empirical screening next to the SPH results", _screening_page(case))
            if case.screening is not None and case.screening.get("validity"):
                pages.add("Empirical screening: validity and references", _validity_page(case))
        made = ["report.pdf", "report/"] + ([anim.name] if anim else [])
        pages.add("Provenance", _provenance_page(case, made))
        pdf = pages.write(case.dir / "report.pdf", subject=case.scene.description)
    return pdf
