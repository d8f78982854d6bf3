"""The PDF report of a batch folder (:func:`build_batch_report`): ``report.pdf`` from ``summary.csv`` and
``batch.json``: the cases, what varied between them, their results against the varied inputs and against the
screening."""
from __future__ import annotations

import json
import math
import re
import textwrap
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from landsurge.reports.pages import CONTENT, PAGE, RC, _Graphics, _Pages, _paragraphs, _row_heights, _table, fmt


# ----------------------------------------------------------------------------- batch report
RESULTS = [("max_wave_amplitude_m", "max wave amplitude (m)"), ("max_runup_m", "max run-up (m)"),
           ("max_slide_speed_mps", "max slide speed (m/s)"), ("max_wave_height_m", "max wave height (m)")]
SCREEN_PAIRS = [("max_wave_amplitude_m", "screen_amplitude_max_m", "max wave amplitude (m)"),
                ("max_wave_height_m", "screen_wave_height_max_m", "max wave height (m)"),
                ("max_runup_m", "screen_runup_m", "max run-up (m)"),
                ("impact_speed_mps", "screen_impact_speed_mps", "impact speed (m/s)")]


# scene fields that describe a case in words (not inputs to plot results against)
TEXT_FIELDS = ("description", "name")
# relative tolerance of "the same value" when a case's input is compared with the base scene's
SAME_VALUE_REL_TOL = 1e-9
FADED_COLOR = "#c8c8c8"


def _overtopped(row) -> bool:
    """Whether a summary row's run-up was cut off by the end of the modelled far bank (a lower bound)."""
    return str(row.get("runup_status", "")).strip() == "overtopped"


def _is_ok(status):
    return str(status).strip().lower() == "ok"


def _is_invalid(status):
    """A row that failed validation (status 'invalid: ...'): its scene never built, so its inputs never ran."""
    return str(status).strip().lower().startswith("invalid")


def _numeric(series):
    if series.dtype == bool or series.dtype == object and set(series.dropna().unique()) <= {True, False}:
        return None
    values = pd.to_numeric(series, errors="coerce")
    if values.notna().sum() == series.notna().sum() and values.notna().any():
        return values
    return None


def _comparable(value):
    """An input value from summary.csv or from batch.json in one form, so that the two compare: None for a
    missing value, numbers as float, text read back as the YAML the batch wrote it as ('[1, 2]' in summary.csv
    is the list [1, 2] of batch.json, '2600' is 2600.0), lists and mappings element by element."""
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, str):
        import yaml

        text = value.strip()
        if not text:
            return None
        try:
            parsed = yaml.safe_load(text)
        except yaml.YAMLError:
            return text
        if isinstance(parsed, str):
            return parsed
        return _comparable(parsed) if parsed is None or isinstance(parsed, (bool, int, float, list, dict)) else text
    if isinstance(value, (list, tuple)):
        return [_comparable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _comparable(v) for k, v in value.items()}
    return str(value)


def _same_comparable(a, b, rel_tol):
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=rel_tol, abs_tol=0.0)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same_comparable(x, y, rel_tol) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same_comparable(a[k], b[k], rel_tol) for k in a)
    return a == b


def _same_value(a, b, rel_tol=SAME_VALUE_REL_TOL) -> bool:
    """Whether two values of an input are the same: numbers to a relative tolerance (a value read back from
    summary.csv against the base scene's from batch.json), text, flags, lists and missing values exactly."""
    return _same_comparable(_comparable(a), _comparable(b), rel_tol)


def _input_text(value) -> str:
    """An input value as a table would give it: numbers to 6 significant figures (an input is not a result to
    round to 3: a start of 23.16 m stays 23.16), lists as one-line YAML, an unset value as 'none'."""
    value = _comparable(value)
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, str):
        return value
    from landsurge.scenes.fields import yaml_value

    text = yaml_value(value)
    return text if len(text) <= 60 else text[:57] + "..."


def cases_varying_only(table, label, base_values, input_labels):
    """Which rows of ``table`` show the effect of the input column ``label`` alone: the rows equal to the base
    in every other column of ``input_labels`` (the base case itself and the cases that vary only ``label``).
    ``base_values`` maps a column to its base value; a column it lacks has no base, so no row equals it.
    Returns a boolean Series on the table's index."""
    alone = pd.Series(True, index=table.index)
    for other in input_labels:
        if other == label or other not in table:
            continue
        if other not in base_values:
            return pd.Series(False, index=table.index)
        base = base_values[other]
        alone &= table[other].map(lambda value, base=base: _same_value(value, base)).astype(bool)
    return alone


def most_common_values(table, input_labels):
    """Each input column's most common value among the valid rows (status not 'invalid: ...'), the earliest
    row's value on a tie: the stand-in base for a batch.json that does not record the base scene's values."""
    valid = table[~table["status"].map(_is_invalid)] if "status" in table else table
    common = {}
    for label in input_labels:
        if label not in valid:
            continue
        groups = _value_groups(valid[label])
        if groups:
            common[label] = max(groups, key=lambda group: group[1])[0]
    return common


def _base_values(batch, table, inputs):
    """The base value of each input column (column -> value) and, in words, where it comes from: the base
    scene's values that the batch recorded in batch.json (``base_inputs``), else the most common value of each
    column among the valid cases."""
    recorded = batch.get("base_inputs")
    if isinstance(recorded, dict):
        values = {label: recorded[path] for path, label in inputs if path in recorded}
        missing = [label for _, label in inputs if label not in values]
        note = "base: the base scene's values (recorded in batch.json)"
        if missing:
            values.update(most_common_values(table, missing))
            note += (f"; for {', '.join(missing)}, which batch.json does not record, the most common value among "
                     "the valid cases")
        return values, note
    several = batch.get("base_inputs_by_scene") or (isinstance(batch.get("base_scene"), list)
                                                    and len(batch["base_scene"]) > 1)
    why = ("the cases have several base scenes, which may also differ in fields that are not table columns"
           if several else "batch.json does not record the base scene's values")
    return (most_common_values(table, [label for _, label in inputs]),
            f"base: the most common value of each input among the valid cases (the earliest case's on a tie), "
            f"as {why}")


def _value_groups(values) -> list[list]:
    """The different values (:func:`_same_value`) of a column as [value, count], in the order of their first
    appearance.  A column of numbers is grouped in sorted order, so a batch of thousands of cases stays fast;
    any other column value by value."""
    values = list(values)
    comparable = [_comparable(value) for value in values]
    if all(isinstance(c, float) or c is None for c in comparable):
        members: list[list[int]] = []         # the rows of each group
        missing = [k for k, c in enumerate(comparable) if c is None]
        for k in sorted((k for k, c in enumerate(comparable) if c is not None), key=lambda k: comparable[k]):
            if not members or not math.isclose(comparable[k], comparable[members[-1][0]],
                                               rel_tol=SAME_VALUE_REL_TOL, abs_tol=0.0):
                members.append([])
            members[-1].append(k)
        if missing:
            members.append(missing)
        return [[values[min(rows)], len(rows)] for rows in sorted(members, key=min)]
    groups: list[list] = []
    for value in values:
        for group in groups:
            if _same_value(value, group[0]):
                group[1] += 1
                break
        else:
            groups.append([value, 1])
    return groups


def _distinct_count(values) -> int:
    """How many different values (:func:`_same_value`) a column holds."""
    return len(_value_groups(values))


def _case_errors(batch, table):
    errors = {}
    cases = batch.get("cases") or []
    for c in cases:
        if isinstance(c, dict) and c.get("case_id") is not None:
            msg = c.get("error") or (c.get("status") if not _is_ok(c.get("status", "ok")) else None)
            if msg:
                errors[str(c["case_id"])] = str(msg)
    for _, row in table.iterrows():
        cid = str(row.get("case_id"))
        if not _is_ok(row.get("status")) and cid not in errors:
            err = row.get("error") if "error" in table and isinstance(row.get("error"), str) else None
            errors[cid] = err or str(row.get("status"))
    return errors


def _batch_title_page(name, batch, table, inputs, fixed, errors, base_values=None, base_note=None):
    """The summary page: the batch, its varied inputs (ranges over the valid cases only: a rejected value
    never ran), the extremes and the failures; in 10 pt, or smaller where that lets it end above the footer."""
    valid = table[~table["status"].map(_is_invalid)] if "status" in table else table
    n_invalid = len(table) - len(valid)
    base_values = base_values or {}

    def body(fig, size):
        gap = size / 10.0
        ok = int(table["status"].map(_is_ok).sum()) if "status" in table else 0
        fig.text(0.05, 0.87, name, fontsize=22, weight="bold", va="top")
        listed = [str(c.get("case_id") if isinstance(c, dict) else c) for c in batch.get("cases") or []]
        missing = [c for c in listed if c not in set(table["case_id"].astype(str))]
        count = f"{len(table)}: {ok} ok, {len(table) - ok} failed"
        if n_invalid:
            count += f" ({n_invalid} invalid)"
        if missing:
            count += f"; {len(missing)} not finished ({', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''})"
        base = batch.get("base_scene", "n/a")
        rows = [["Case table", str(batch.get("table", "n/a"))],
                ["Base scene", ", ".join(map(str, base)) if isinstance(base, list) else str(base)],
                ["Cases", count],
                ["Wall time of the batch", fmt(batch.get("wall_time_s"), "s")],
                ["Workers / scheduler", f"{batch.get('workers', 'n/a')} / {batch.get('scheduler', 'n/a')}"],
                ["Started / finished", f"{batch.get('started', 'n/a')} / {batch.get('finished', 'n/a')}"]]
        y = _table(fig, 0.05, 0.79, [0.2, 0.7], ["Item", "Value"], rows, fontsize=size)
        if errors:
            fig.text(0.05, y - 0.02 * gap, f"{len(errors)} case(s) failed (errors on the table pages)",
                     fontsize=size + 1, weight="bold", va="top", color="#b00020")
            y -= 0.035 * gap
        fig.text(0.05, y - 0.035 * gap, "Varied inputs", fontsize=size + 2, weight="bold", va="top")
        vrows = []
        for path, label in inputs:
            col = valid[label]
            num = _numeric(col)
            if num is None:
                span = ", ".join(sorted(col.dropna().astype(str).unique()))
            elif math.isclose(float(num.min()), float(num.max()), rel_tol=SAME_VALUE_REL_TOL):
                span = fmt(num.min())
            else:
                span = f"{fmt(num.min())} to {fmt(num.max())}"
            vrows.append([label, path, str(col.nunique()), span,
                          _input_text(base_values[label]) if label in base_values else "n/a"])
        if vrows:
            y = _table(fig, 0.05, y - 0.065 * gap, [0.2, 0.22, 0.1, 0.26, 0.12],
                       ["Column", "Scene field", "distinct values", "range", "base"], vrows, fontsize=size - 1)
        else:
            y = _paragraphs(fig, 0.05, y - 0.065 * gap, ["none: every case has the same inputs"], fontsize=size)
        notes = []
        if n_invalid:
            notes.append(f"Distinct values and ranges over the {len(valid)} valid case(s): the {n_invalid} row(s) "
                         "that failed validation are left out (their values are on the table pages).")
        if vrows and base_note:
            notes.append(base_note[0].upper() + base_note[1:] + ".")
        if fixed:
            same = "; ".join(f"{lab} = {_input_text(valid[lab].dropna().iloc[0])}" if valid[lab].notna().any()
                             else f"{lab} = empty" for _, lab in fixed)
            notes.append(f"Same in every {'valid ' if n_invalid else ''}case: {same}")
        if notes:
            y = _paragraphs(fig, 0.05, y - 0.02 * gap, notes, fontsize=size - 1, width=0.9)
        if ok:
            okt = table[table["status"].map(_is_ok)]
            lines = []
            for col, label in RESULTS:
                if col in okt and pd.to_numeric(okt[col], errors="coerce").notna().any():
                    v = pd.to_numeric(okt[col], errors="coerce")
                    k = v.idxmax()
                    bound = "≥ " if col == "max_runup_m" and _overtopped(okt.loc[k]) else ""
                    lines.append(f"Largest {label.split(' (')[0]}: {bound}{fmt(v[k], label.split('(')[-1].rstrip(')'))} "
                                 f"in case {okt.loc[k, 'case_id']}")
            cut = [str(c) for c, (_, r) in zip(okt["case_id"], okt.iterrows()) if _overtopped(r)]
            if cut:
                lines.append(f"Run-up cut off by the end of the modelled far bank in {len(cut)} case(s) "
                             f"({', '.join(cut[:8])}{' ...' if len(cut) > 8 else ''}): their run-ups are lower bounds")
            fig.text(0.05, y - 0.035 * gap, "Extremes over the ok cases", fontsize=size + 2, weight="bold",
                     va="top")
            y = _paragraphs(fig, 0.05, y - 0.07 * gap, lines, fontsize=size, bullet="• ")
        return y

    size = next((size for size in (10.0, 9.0, 8.0) if body(Figure(figsize=PAGE), size) >= 0.06), 7.0)

    def draw(fig):
        body(fig, size)
    return draw


BATCH_TABLE_COLUMNS = [("status", "status", "", None), ("max_slide_speed_mps", "max slide speed", "m/s", 3),
                       ("impact_speed_mps", "impact speed", "m/s", 3),
                       ("max_wave_amplitude_m", "max amplitude", "m", 3),
                       ("x_of_max_wave_amplitude_m", "x of max amplitude", "m", 3),
                       ("max_wave_height_m", "max wave height", "m", 3), ("max_runup_m", "max run-up", "m", 3),
                       ("ratio_amplitude_screen_to_sph", "amplitude screen / SPH", "", 2),
                       ("ratio_runup_screen_to_sph", "run-up screen / SPH", "", 2),
                       ("max_density_error", "density error", "%", 2), ("run_time_s", "run time", "s", 3)]


def _fit_widths(header, rows, fontsize, total):
    """Column widths (page fractions adding up to ``total``) from the longest cell and the longest header word."""
    char = fontsize / 72.0 / PAGE[0]
    need = []
    for k, head in enumerate(header):
        cells = max([len(str(r[k])) for r in rows] or [1])
        # a dotted path wraps after its dots and underscores (see _wrap): its longest piece sets the width
        words = max(len(w) for w in re.split(r"\s+|(?<=[._/])", str(head)) if w) if str(head).strip() else 1
        need.append(max(cells * 0.62, words * 0.7, 3.0) * char + 0.012)
    scale = total / sum(need)
    return [w * scale for w in need], scale


def _batch_table_pages(table, inputs, errors, notes=None):
    cols = [c for c in BATCH_TABLE_COLUMNS if c[0] in table]
    header = ["case"] + [label for _, label in inputs] + [f"{lab} ({u})" if u else lab for _, lab, u, _ in cols]
    n_in = len(inputs)
    aligns = ["left"] + ["right"] * n_in + ["left" if c[0] == "status" else "right" for c in cols]
    rows, colors = [], []
    for _, r in table.iterrows():
        ok = _is_ok(r.get("status"))
        row = [str(r.get("case_id"))]
        for _, label in inputs:
            v = r.get(label)
            row.append(fmt(v) if isinstance(v, (int, float, np.number)) and not isinstance(v, bool) else str(v))
        for key, _, unit, sig in cols:
            v = r.get(key)
            if key == "status":
                row.append("ok" if ok else "FAILED")
            elif not ok:
                row.append("—")
            elif unit == "%":
                row.append(fmt(100.0 * float(v), "", sig) if pd.notna(v) else "n/a")
            elif key == "max_runup_m" and _overtopped(r):
                row.append("≥ " + fmt(v, "", sig) + " overtopped" if pd.notna(v) else "n/a")
            else:
                row.append(fmt(v, "", sig) if pd.notna(v) else "n/a")
        rows.append(row)
        colors.append(None if ok else "#b00020")
    font = 7.5
    for font in (7.5, 7.0, 6.5, 6.0):
        widths, scale = _fit_widths(header, rows, font, total=0.92)
        if scale >= 0.97:
            break
    heights, _ = _row_heights([header] + rows, widths, font)
    pages, start, room = [], 0, 0.80
    while start < len(rows) or not pages:
        used, stop = heights[0], start
        while stop < len(rows) and used + heights[stop + 1] < room:
            used += heights[stop + 1]
            stop += 1
        stop = max(stop, min(start + 1, len(rows)))
        chunk = slice(start, stop)
        chunk_errors = [(rows[k][0], errors.get(rows[k][0])) for k in range(start, stop) if colors[k]]
        chunk_notes = [(rows[k][0], (notes or {}).get(rows[k][0])) for k in range(start, stop)
                       if (notes or {}).get(rows[k][0])]

        def draw(fig, chunk=chunk, chunk_errors=chunk_errors, chunk_notes=chunk_notes):
            y = _table(fig, 0.05, 0.895, widths, header, rows[chunk], fontsize=font, aligns=aligns,
                       row_colors=colors[chunk])
            if chunk_notes:
                y = _paragraphs(fig, 0.05, y - 0.02, [f"{cid}: {text}" for cid, text in chunk_notes], fontsize=8,
                                width=0.9, color="#333333", bullet="• ")
            if chunk_errors:
                fig.text(0.05, y - 0.02, "Failed cases", fontsize=10, weight="bold", va="top", color="#b00020")
                _paragraphs(fig, 0.05, y - 0.045, [f"{cid}: {err}" for cid, err in chunk_errors], fontsize=8.5,
                            width=0.9, color="#b00020", bullet="• ")
        pages.append(draw)
        start = stop
        if start >= len(rows):
            break
    return pages


def _draw_against(table, label, results, path=None, base_values=None, input_labels=(), base_note=""):
    """Each result against one input.  Only the base case and the cases that differ from the base in this
    input alone (:func:`cases_varying_only`) show its effect: they are drawn filled and, for a numeric input,
    joined in its order; the other ok cases also vary other inputs, so they are drawn faded and never joined,
    and no other input's trend reads as this one's.  Without ``base_values`` every case is drawn filled."""
    ok = table[table["status"].map(_is_ok)]
    alone = (cases_varying_only(ok, label, base_values, input_labels) if base_values is not None
             else pd.Series(True, index=ok.index))
    num = _numeric(ok[label]) if len(ok) else None
    base = base_values.get(label) if base_values else None
    base_x = _comparable(base) if num is not None else None
    base_x = base_x if isinstance(base_x, float) else None
    distinct_alone = _distinct_count(ok.loc[alone, label])
    filled_label = (f"the base case and the cases that vary only {label}" if base_values is not None
                    else "the ok cases")
    faded_label = "cases that also vary other inputs"
    # the faded cases away from the base value vary this input together with others: they are named
    confounded = ~alone & ~ok[label].map(lambda value: _same_value(value, base)).astype(bool)

    notes = [(f"filled: {filled_label}; faded: {faded_label} ({int((~alone).sum())})"
              + (f"; dotted line: the base value {_input_text(base)}" if base_x is not None else
                 f"; base value {_input_text(base)}" if base_values is not None else ""), "#555555", 8.0),
             ((base_note + "; " if base_note else "") + "ok cases only; failed cases are listed on the table pages",
              "#555555", 8.0)]
    if base_values is not None and distinct_alone < 2:
        notes.insert(0, (f"No two ok cases differ in {label} alone: the filled points show at most one value of "
                         f"it and the faded ones mix the effects of several inputs, so no trend of {label} can be "
                         "read here.", "#b00020", 8.5))
    # wrapped to the page's width, stacked up from the bottom of the graphic
    note_lines = [(text, color, size) for note, color, size in notes
                  for text in textwrap.wrap(note, width=150, break_on_hyphens=False)]

    def draw(c):
        gs = c.add_gridspec(2, 2, left=0.08, right=0.98, bottom=0.09 + 0.028 * len(note_lines), top=0.9,
                            hspace=0.35, wspace=0.25)
        if num is None:
            cats = sorted(ok[label].astype(str).unique())
            x = ok[label].astype(str).map({cat: i for i, cat in enumerate(cats)}).astype(float)
        else:
            x = num
        for k, (col, ylabel) in enumerate(results):
            ax = c.add_subplot(gs[k // 2, k % 2])
            y = pd.to_numeric(ok[col], errors="coerce") if col in ok else pd.Series(np.nan, index=ok.index)
            if (~alone).any():
                ax.plot(x[~alone].to_numpy(), y[~alone].to_numpy(), "o", color=FADED_COLOR, ms=5, zorder=2,
                        label=faded_label)
                if confounded.sum() <= 15:
                    for cid, xi, yi in zip(ok["case_id"][confounded], x[confounded], y[confounded]):
                        if np.isfinite(xi) and np.isfinite(yi):
                            ax.annotate(str(cid), (xi, yi), xytext=(4, 2), textcoords="offset points",
                                        fontsize=6.5, color="#888888")
            order = np.argsort(x[alone].to_numpy(), kind="stable")
            ax.plot(x[alone].to_numpy()[order], y[alone].to_numpy()[order], "-o" if num is not None else "o",
                    color="tab:blue", lw=1.0, ms=6, zorder=3, label=filled_label)
            if base_x is not None:
                ax.axvline(base_x, color="#777777", ls=":", lw=0.9, zorder=1, label="the base value")
            if not y.notna().any():
                ax.text(0.5, 0.5, "no value in any ok case", transform=ax.transAxes, ha="center", va="center",
                        fontsize=9, color="#555555")
            if num is None:
                ax.set_xticks(range(len(cats)), cats)
                ax.set_xlim(-0.5, len(cats) - 0.5)
            ax.set_xlabel(label if not path or path == label else f"{label} (scene field {path})")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
        if c.axes:
            handles, names = c.axes[0].get_legend_handles_labels()
            c.legend(handles, names, loc="upper center", ncol=len(names), fontsize=8, frameon=False)
        for k, (text, color, size) in enumerate(reversed(note_lines)):
            c.text(0.5, 0.005 + 0.028 * k, text, ha="center", va="bottom", fontsize=size, color=color)
    return draw


def _volume(table, batch):
    """The slide's cross-section (length x thickness, m^2) of every case, with its name, unit and formula in
    words, when both are input columns; else Nones."""
    paths = batch.get("input_columns") or []
    labels = batch.get("input_column_labels") or paths
    column = {p: p if p in table else lab for p, lab in zip(paths, labels)}
    length, thick = column.get("slide.length_m"), column.get("slide.thickness_m")
    if length in table and thick in table:
        return (pd.to_numeric(table[length], errors="coerce") * pd.to_numeric(table[thick], errors="coerce"),
                "slide cross-section", "m²", f"{length} × {thick}")
    return None, None, None, None


def _draw_amplitude_vs_impact(table, colour, name, unit, formula, inputs):
    """Amplitude and run-up against the impact speed over the ok cases, coloured by the slide's cross-section
    (``colour``: values on the table's index) or else by the first varied input.  A colour that takes one value
    over the drawn cases gets no colour bar (a bar over one value would show a made-up range): the plot says
    'all cases: NAME VALUE' instead."""
    okmask = table["status"].map(_is_ok)
    ok = table[okmask]
    clabel = None
    if colour is not None:
        colour = pd.to_numeric(colour[okmask], errors="coerce")
        clabel = f"{name} {formula} ({unit})" if formula else f"{name} ({unit})"
    elif inputs and len(ok) and _numeric(ok[inputs[0][1]]) is not None:
        from landsurge.scenes.fields import unit_of

        colour, name, formula = pd.to_numeric(ok[inputs[0][1]], errors="coerce"), inputs[0][1], ""
        unit = unit_of(inputs[0][0])
        clabel = f"{name} ({unit})" if unit else name
    if colour is not None and not colour.notna().any():
        colour = None
    x_all = pd.to_numeric(ok["impact_speed_mps"], errors="coerce") if "impact_speed_mps" in ok else None
    drawn = pd.Series(False, index=ok.index)
    for col in ("max_wave_amplitude_m", "max_runup_m"):
        if col in ok and x_all is not None:
            drawn |= x_all.notna() & pd.to_numeric(ok[col], errors="coerce").notna()
    single = None      # the one colour value of every drawn case
    norm = None
    if colour is not None:
        drawn &= colour.notna()
        values = colour[drawn] if drawn.any() else colour.dropna()
        lo, hi = float(values.min()), float(values.max())
        if math.isclose(lo, hi, rel_tol=SAME_VALUE_REL_TOL):
            single, colour = lo, None
        else:
            norm = Normalize(lo, hi)

    def draw(c):
        gs = c.add_gridspec(1, 3, width_ratios=[1, 1, 0.04], left=0.07, right=0.92, bottom=0.12, top=0.9,
                            wspace=0.3)
        art = None
        for k, (col, ylabel) in enumerate([("max_wave_amplitude_m", "max wave amplitude (m)"),
                                           ("max_runup_m", "max run-up (m)")]):
            ax = c.add_subplot(gs[k])
            if col in ok and x_all is not None:
                y = pd.to_numeric(ok[col], errors="coerce")
                good = (x_all.notna() & y.notna()).to_numpy().copy()
                if colour is not None:
                    good &= colour.notna().to_numpy()
                x, y = x_all[good], y[good]
                if colour is not None:
                    art = ax.scatter(x, y, c=colour[good], cmap="plasma", norm=norm, s=40, edgecolors="k",
                                     linewidths=0.4)
                else:
                    ax.scatter(x, y, color="tab:blue", s=40, edgecolors="k", linewidths=0.4)
                for cid, xi, yi in zip(ok["case_id"][good], x, y):
                    ax.annotate(str(cid), (xi, yi), xytext=(4, 3), textcoords="offset points", fontsize=7,
                                color="#555555")
            ax.set_xlabel("impact speed (m/s)")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
        if art is not None:
            c.colorbar(art, cax=c.add_subplot(gs[2]), label=clabel)
        elif single is not None:
            c.suptitle(f"all cases: {name} {fmt(single, unit)}" + (f" ({formula})" if formula else ""),
                       fontsize=10, y=0.97)
    return draw


def _draw_screen_vs_sph(table):
    ok = table[table["status"].map(_is_ok)]
    pairs = [p for p in SCREEN_PAIRS if p[0] in ok and p[1] in ok]

    def draw(c):
        gs = c.add_gridspec(2, 2, left=0.08, right=0.98, bottom=0.1, top=0.92, hspace=0.35, wspace=0.25)
        inside = ok["screen_inside_validity"].map(lambda v: str(v).strip().lower() in ("true", "1", "1.0")) \
            if "screen_inside_validity" in ok else pd.Series(True, index=ok.index)
        for k, (sph, scr, label) in enumerate(pairs[:4]):
            ax = c.add_subplot(gs[k // 2, k % 2])
            x = pd.to_numeric(ok[sph], errors="coerce")
            y = pd.to_numeric(ok[scr], errors="coerce")
            ax.plot(x[inside], y[inside], "o", color="tab:blue", ms=6, label="inside validity")
            if (~inside).any():
                ax.plot(x[~inside], y[~inside], "o", mfc="none", color="tab:red", ms=6, label="outside validity")
            both = pd.concat([x, y]).dropna()
            if len(both):
                positive = both[both > 0]
                log = len(positive) == len(both) and float(positive.max()) > 20.0 * float(positive.min())
                if log:   # values spread over decades: log axes, the 1:1 line stays a diagonal
                    lo, hi = float(positive.min()) / 1.5, float(positive.max()) * 1.5
                    ax.set_xscale("log")
                    ax.set_yscale("log")
                else:
                    lo, hi = 0.0, float(both.max()) * 1.1
                grid = np.array([lo, hi])
                ax.plot(grid, grid, "k-", lw=0.8, label="1:1")
                ax.plot(grid, 2 * grid, ":", color="#777777", lw=0.8, label="2:1 and 1:2")
                ax.plot(grid, 0.5 * grid, ":", color="#777777", lw=0.8)
                ax.set_xlim(lo, hi)
                ax.set_ylim(lo, hi)
            ax.set_xlabel(f"SPH {label}")
            ax.set_ylabel(f"screening {label}")
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
        if c.axes:
            handles, labels = c.axes[0].get_legend_handles_labels()
            c.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8, frameon=False)
    return draw


def build_batch_report(batch_dir) -> Path:
    """Write batch_dir/report.pdf from batch_dir/summary.csv and batch.json (and its PNGs under
    batch_dir/report/). Returns the PDF's path."""
    batch_dir = Path(batch_dir)
    batch = json.loads((batch_dir / "batch.json").read_text()) if (batch_dir / "batch.json").is_file() else {}
    table = pd.read_csv(batch_dir / "summary.csv")
    if "status" not in table:
        table["status"] = "ok"
    paths = list(batch.get("input_columns") or [])
    labels = list(batch.get("input_column_labels") or paths)
    # summary.csv names an input column by its scene path, not by the table's label: an alias such as dx_m is
    # also the name of a run column (the run's spacing); a folder written with the labels has those
    columns = [path if path in table else lab for path, lab in zip(paths, labels)]
    # free-text scene fields label a case; they are listed with the table, not plotted as inputs
    notes = {str(r["case_id"]): str(r[col]) for p, col in zip(paths, columns) if p in TEXT_FIELDS and col in table
             for _, r in table.iterrows() if pd.notna(r[col])}
    inputs = [(p, col) for p, col in zip(paths, columns) if col in table and p not in TEXT_FIELDS]
    valid = ~table["status"].map(_is_invalid)
    # the table pages show every column that differs between rows (a rejected value next to its error); the
    # summary and the plots only the inputs that differ between the valid cases (a rejected value never ran)
    differing = [(p, lab) for p, lab in inputs if table[lab].nunique(dropna=True) > 1]
    varied = [(p, lab) for p, lab in inputs if _distinct_count(table.loc[valid, lab]) > 1]
    base_values, base_note = _base_values(batch, table, varied)
    errors = _case_errors(batch, table)
    folder = batch_dir / "report"
    folder.mkdir(exist_ok=True)
    graphics = _Graphics(folder)
    name = batch_dir.resolve().name
    pages = _Pages(name, "landsurge batch report")
    with matplotlib.rc_context(RC):
        fixed = [(p, lab) for p, lab in inputs if (p, lab) not in varied]
        pages.add(f"Batch {name}: summary", _batch_title_page(name, batch, table, varied, fixed, errors,
                                                              base_values, base_note))
        table_pages = _batch_table_pages(table, differing or inputs, errors, notes)
        for k, draw in enumerate(table_pages, 1):
            pages.add(f"Results of every case ({k} of {len(table_pages)})", draw)
        results = [(c, lab) for c, lab in RESULTS if c in table]
        n_ok = int(table["status"].map(_is_ok).sum())
        if n_ok and results:
            # an input that is the same in every valid case confounds nothing: only the varied ones are compared
            varied_labels = [lab for _, lab in varied]
            for path, label in varied:
                safe = "".join(ch if ch.isalnum() else "_" for ch in label)
                pages.add(f"Results against {label}",
                          lambda fig, label=label, safe=safe, path=path: graphics.place(
                              fig, CONTENT, _draw_against(table, label, results, path, base_values, varied_labels,
                                                          base_note), f"against_{safe}.png"))
            if "impact_speed_mps" in table:
                colour = _volume(table, batch)
                pages.add("Wave amplitude and run-up against the impact speed",
                          lambda fig: graphics.place(fig, CONTENT, _draw_amplitude_vs_impact(
                              table, *colour, varied), "amplitude_vs_impact.png"))
            if any(p[0] in table and p[1] in table for p in SCREEN_PAIRS):
                pages.add("Empirical screening against SPH",
                          lambda fig: graphics.place(fig, CONTENT, _draw_screen_vs_sph(table), "screening_vs_sph.png"))
        pdf = pages.write(batch_dir / "report.pdf", subject=f"batch {name}")
    return pdf
