"""Case tables for batch studies: the settable scene columns, reading .xlsx/.csv tables, templates.

A case table has one row per case.  Its columns are ``case_id`` (required, unique, safe as a folder
name), optionally ``base_scene`` (the scene file each row starts from; or a ``settings`` sheet with a
``base_scene | path`` row), and any number of scene columns named by their dotted path into the scene
(``slide.friction_angle_deg``, ``valley.water_level_m``, ...) or by a short alias (:data:`ALIASES`).
An empty cell keeps the base scene's value.  A formula cell counts with the result the workbook stores for
it (Excel and LibreOffice store one when saving); without one (a workbook written by a program that does not
compute formulas) plain arithmetic such as ``=2000*1.1`` is evaluated and any other formula, like an Excel
error value, makes its row invalid, naming the cell.

The settable columns are found by walking the pydantic :class:`~landsurge.scenes.schema.Scene` model: every
scalar field (number, text, choice, true/false) is a column; list fields (``valley.profile_m``,
``output.snapshot_times_s``, ``gauges``, ...) are columns whose cell holds YAML text, e.g.
``[4.0, 8.0]``.  ``null`` in a cell clears an optional field.
"""
from __future__ import annotations

import ast
import csv
import difflib
import math
import os
import re
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Optional

import numpy as np
import yaml
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from landsurge.output.files import atomic_path, atomic_write_text, excel_number_format
from landsurge.scenes.fields import bounds_text, unit_of, yaml_value

CASE_ID = "case_id"
BASE_SCENE = "base_scene"
CASES_SHEET = "cases"
COLUMNS_SHEET = "columns"
SETTINGS_SHEET = "settings"

#: short column names accepted in a table, and the scene path each one sets
ALIASES = {
    "dx_m": "resolution.dx_m",
    "t_end_s": "time.t_end_s",
    "water.level_m": "valley.water_level_m",
}

_CASE_ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,79}$")
_RESERVED_NAMES = {"con", "prn", "aux", "nul", *(f"com{k}" for k in range(1, 10)), *(f"lpt{k}" for k in range(1, 10))}

# unit suffixes of the field names, longest first
# meanings of the fields whose pydantic Field has no description
_MEANINGS = {
    "name": "scene name (letters, digits, _ . -)",
    "description": "free text describing the scene or case",
    "preset": "named solver preset the solver block starts from",
    "gravity_mps2": "gravitational acceleration",
    "tank.length_m": "tank length",
    "tank.height_m": "tank height",
    "tank.open_top": "no wall along the tank's top",
    "water.density_kgm3": "water density at rest",
    "slide.kind": "rigid body or deforming soil slide",
    "slide.mode": "how the slide moves: its own equation of motion (empirical forces or coupled to the "
                  "SPH water) or a prescribed distance-time curve",
    "slide.shape": "outline of the slide",
    "slide.density_kgm3": "bulk density of the slide material",
    "slide.friction_angle_deg": "basal friction angle (mu = tan angle)",
    "slide.friction_coefficient": "basal friction coefficient mu (instead of the angle)",
    "slide.drag_coefficient": "drag coefficient c_d of the water on the slide (empirical mode)",
    "slide.added_mass_coefficient": "added-mass coefficient C_m (empirical mode)",
    "slide.initial_speed_mps": "slide speed at t = 0",
    "slide.prescribed.time_column": "time column of the prescribed-motion file",
    "slide.prescribed.position_column": "distance column of the prescribed-motion file",
    "gauges": "wave gauges: YAML list of {name, x_m}",
    "probes": "probes: YAML list of {name, kind, x_m, y_m}",
    "experiments": "experimental overlays: YAML list (see the scene files)",
    "resolution.dx_m": "particle spacing",
    "time.t_end_s": "simulated end time",
    "solver.lattice": "initial particle lattice",
    "solver.kernel.name": "SPH smoothing kernel",
    "solver.viscosity.name": "viscosity model",
    "solver.eos.gamma": "exponent of the Tait equation of state",
    "solver.eos.sound_speed_rule": "how the artificial sound speed c0 is chosen",
    "solver.walls.name": "wall boundary model",
    "solver.walls.pressure_clamp": "clamp negative wall pressures to zero",
    "solver.walls.slip": "wall velocity condition",
    "solver.walls.lj_p1": "Lennard-Jones exponent p1",
    "solver.walls.lj_p2": "Lennard-Jones exponent p2",
    "solver.density_diffusion.name": "density diffusion term",
    "solver.density_diffusion.delta": "density diffusion coefficient delta",
    "solver.density_reinit.name": "density re-initialisation filter",
    "solver.density_reinit.every_steps": "steps between density re-initialisations",
    "solver.xsph.epsilon": "XSPH velocity smoothing coefficient",
    "solver.free_surface.reset_density": "reset free-surface particles to the rest density",
    "solver.integrator.name": "time integrator",
    "solver.integrator.cfl": "CFL number of the time step",
    "solver.integrator.dt_max_s": "largest time step",
    "output.progress": "show the solver's progress bar",
}

# examples of the YAML-text columns
_EXAMPLES = {
    "valley.profile_m": "[[0, 72], [82.42, 42], [124.42, 0], [164.42, 0], [411.93, 100]]",
    "slide.vertices_m": "[[0, 0], [40, 0], [20, 10]]",
    "gauges": "[{name: G1, x_m: 110.0}, {name: G2, x_m: 170.0}]",
    "probes": "[{name: P1, kind: pressure, x_m: 1.0, y_m: 0.1}]",
    "water.blocks": "[{x_min_m: 0, x_max_m: 1, y_max_m: 2}]",
    "experiments": "[{probe: P1, dataset: zhou_2d_p1, time_column: t_s, value_column: p_Pa, length_scale_m: 0.6}]",
    "output.snapshot_times_s": "[4.0, 8.0] (an empty list [] writes none)",
}

# columns a template prefills (those the scene sets), in this order
TEMPLATE_COLUMNS = [
    "valley.water_level_m", "slide.kind", "slide.mode", "slide.length_m", "slide.thickness_m",
    "slide.start_s_m", "slide.density_kgm3", "slide.friction_angle_deg", "slide.friction_coefficient",
    "resolution.dx_m", "time.t_end_s",
]
TEMPLATE_COLUMNS_TANK = ["resolution.dx_m", "time.t_end_s", "solver.kernel.name", "solver.viscosity.alpha",
                         "solver.eos.sound_speed_coefficient"]


class TableError(ValueError):
    """A table-level problem (file, sheet, case_id, base scene, unknown column): nothing runs."""


# ----------------------------------------------------------------------------- the settable columns
@dataclass(frozen=True)
class ColumnSpec:
    """One settable scene column, from the pydantic model."""

    path: str
    meaning: str
    unit: str
    allowed: str
    default: Any          # the model's default (``"required"`` when it has none)
    how: str              # how a cell is written: "number", "text", "true or false", "YAML list", ...
    text: bool            # the cell is kept as text (str / choice fields)
    yaml: bool            # the cell holds YAML text (lists, mappings)


def _unwrap_optional(annotation):
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        optional = len(args) < len(typing.get_args(annotation))
        if len(args) == 1:
            return args[0], optional
        return annotation, optional
    return annotation, False


def _is_model(annotation) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _describe_type(annotation, metadata, optional: bool) -> tuple[str, str, bool, bool]:
    """(allowed, how, text, yaml) of a leaf field."""
    origin = typing.get_origin(annotation)
    suffix = "; null clears it" if optional else ""
    if origin is Literal:
        choices = ", ".join(str(c) for c in typing.get_args(annotation))
        return f"one of: {choices}{suffix}", "text (one of the choices)", True, False
    if annotation is bool:
        return f"true or false{suffix}", "true or false", False, False
    if annotation in (int, float):
        bounds = bounds_text(metadata) or "any number"
        if annotation is int:
            bounds += " (whole number)"
        return bounds + suffix, "number", False, False
    if annotation is str:
        return (bounds_text(metadata) or "any text") + suffix, "text", True, False
    if origin in (list, tuple, dict) or annotation in (list, tuple, dict):
        bounds = bounds_text(metadata)
        kind = "YAML mapping" if (origin is dict or annotation is dict) else "YAML list"
        example = "{key: value}" if kind == "YAML mapping" else "[4.0, 8.0] or [[0, 72], [82, 42]]"
        allowed = f"{kind}, e.g. {example}" + (f"; {bounds}" if bounds else "") + suffix
        return allowed, f"{kind} as text", False, True
    return f"YAML value{suffix}", "YAML text", False, True


def _default_of(info):
    if info.default is not PydanticUndefined:
        value = info.default
    elif info.default_factory is not None:
        value = info.default_factory()
    else:
        return "required"
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json")
    return value


def settable_columns(model: type[BaseModel] | None = None, prefix: str = "") -> dict[str, ColumnSpec]:
    """Every settable column of the scene model (recursively), keyed by its dotted path."""
    if model is None:
        from landsurge.scenes.schema import Scene

        model = Scene
    out: dict[str, ColumnSpec] = {}
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        annotation, optional = _unwrap_optional(info.annotation)
        if _is_model(annotation):
            out.update(settable_columns(annotation, path + "."))
            continue
        allowed, how, text, as_yaml = _describe_type(annotation, info.metadata, optional)
        if as_yaml and path in _EXAMPLES:
            allowed = re.sub(r"e\.g\. [^;]*", f"e.g. {_EXAMPLES[path]}", allowed, count=1)
        meaning = info.description or _MEANINGS.get(path) or name.replace("_", " ")
        unit = unit_of(name) or ("-" if how == "number" else "")
        out[path] = ColumnSpec(path=path, meaning=meaning, unit=unit, allowed=allowed,
                               default=_default_of(info), how=how, text=text, yaml=as_yaml)
    return out


def resolve_column(label: str, specs: dict[str, ColumnSpec]) -> str:
    """The scene path of a table column label, or :class:`TableError` naming close matches."""
    name = label.strip()
    if name in ALIASES:
        return ALIASES[name]
    if name in specs:
        return name
    names = list(specs) + list(ALIASES)
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.6)
    # also match on the last part (a column "friction_angle_deg" means slide.friction_angle_deg)
    tail = [p for p in specs if p.rsplit(".", 1)[-1] == name.rsplit(".", 1)[-1] and p not in close]
    close = (tail + close)[:4]
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    raise TableError(f"unknown column {label!r}: it is not a scene path{hint} (valid columns: {CASE_ID}, "
                     f"{BASE_SCENE}, the aliases {', '.join(ALIASES)}, and the scene paths "
                     f"{', '.join(specs)})")


class _Blank:
    def __repr__(self):
        return "BLANK"


#: what :func:`coerce_cell` returns for an empty cell (keep the base scene's value)
BLANK = _Blank()

# the YAML spellings of null: a cell that reads as None otherwise (a comment, '#REF!') is refused, not a null
_NULL_TEXTS = {"null", "Null", "NULL", "~"}


class UnreadCell(str):
    """A workbook cell whose value is not known: a formula without a stored result that is not plain
    arithmetic, or an Excel error value.  Its text is what the summary shows in the case's input column;
    :func:`coerce_cell` refuses it with ``reason``, which names the sheet and the cell (e.g. E3)."""

    reason: str

    def __new__(cls, shown: str, reason: str):
        cell = super().__new__(cls, shown)
        cell.reason = reason
        return cell


def coerce_cell(value, spec: ColumnSpec):
    """A cell's value for the scene: :data:`BLANK` for an empty cell (keep the base value), text kept for
    text fields, YAML text parsed for the other fields (``null`` gives None, which clears an optional
    field); raises ValueError for an :class:`UnreadCell`, unreadable YAML, a key given twice in a YAML
    mapping, and text that YAML reads as nothing without being a null (a comment)."""
    from landsurge.scenes.loading import DuplicateKeyError, load_yaml_text

    if isinstance(value, UnreadCell):
        raise ValueError(value.reason)
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return BLANK
    if isinstance(value, str):
        if not value.strip():
            return BLANK
        if spec.text:
            return value.strip()
        try:
            parsed = load_yaml_text(value)
        except DuplicateKeyError as err:
            raise ValueError(f"cannot read {value!r}: key {spec.path}.{err.path} is given twice (a key may "
                             f"appear once in its mapping)") from None
        except yaml.YAMLError as err:
            raise ValueError(f"cannot read {value!r} as YAML: {err}".replace("\n", " ")) from None
        if parsed is None and value.strip() not in _NULL_TEXTS:
            raise ValueError(f"cannot read {value!r}: YAML reads it as nothing (text after # is a comment); "
                             f"write null to clear the field, or quote the text")
        return parsed
    if spec.text:
        if isinstance(value, float) and value.is_integer():
            return str(int(value))
        return str(value)
    return value


def lookup(data: dict, path: str):
    """The value at a dotted path of a nested mapping, or None."""
    node = data
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


# ----------------------------------------------------------------------------- reading tables
@dataclass
class TableRow:
    row: int                      # spreadsheet row number, header = row 1
    case_id: str
    base_scene: Path
    cells: dict[str, Any]         # input column label -> raw cell value (None: blank)


@dataclass
class CaseTable:
    path: Path
    labels: list[str]             # the input columns as written in the table
    paths: list[str]              # the scene path of each label
    rows: list[TableRow]
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def base_scenes(self) -> list[Path]:
        seen: list[Path] = []
        for r in self.rows:
            if r.base_scene not in seen:
                seen.append(r.base_scene)
        return seen

    def spec(self, label: str) -> ColumnSpec:
        return settable_columns()[self.paths[self.labels.index(label)]]


def _cell_text(value) -> Optional[str]:
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    text = str(value).strip()
    return text or None


def _read_xlsx(path: Path) -> tuple[list[str], list[tuple[int, list]], dict]:
    import openpyxl

    try:
        book = openpyxl.load_workbook(path, data_only=True, read_only=True)
        formula_book = openpyxl.load_workbook(path, data_only=False, read_only=True)
    except Exception as err:  # zip or xml errors: not a readable workbook
        raise TableError(f"{path}: cannot read the workbook: {err}") from None
    try:
        names = book.sheetnames
        if CASES_SHEET in names:
            title = CASES_SHEET
        else:
            others = [n for n in names if n not in (SETTINGS_SHEET, COLUMNS_SHEET)]
            if not others:
                raise TableError(f"{path}: no sheet with cases (name it {CASES_SHEET!r})")
            title = others[0]
        rows = _sheet_values(book[title], formula_book[title])
        settings = {}
        if SETTINGS_SHEET in names:
            for cells in _sheet_values(book[SETTINGS_SHEET], formula_book[SETTINGS_SHEET]):
                key = _cell_text(cells[0]) if cells else None
                if key is None or key.lower() in ("key", "setting"):
                    continue
                settings[key] = cells[1] if len(cells) > 1 else None
    finally:
        book.close()
        formula_book.close()
    if not rows:
        raise TableError(f"{path}: sheet {title!r} is empty (expected a header row with {CASE_ID})")
    unread = [c for c in rows[0] if isinstance(c, UnreadCell)]
    if unread:
        raise TableError(f"{path}: the header row: {unread[0].reason}")
    header = [_cell_text(h) for h in rows[0]]
    body = [(k + 2, list(cells)) for k, cells in enumerate(rows[1:])]
    return header, body, settings


def _sheet_values(values_sheet, formulas_sheet) -> list[list]:
    """A sheet's cell values, row by row from row 1 and column A: the values the workbook stores (for a
    formula, the result Excel or LibreOffice stored when saving it); a formula without a stored result gets
    its value from :func:`arithmetic_formula_value` when it is plain arithmetic, else an :class:`UnreadCell`;
    an Excel error value (#DIV/0!, #REF!, ...) is an :class:`UnreadCell` too.  So a cell never silently
    counts as empty or as other text than it holds."""
    from openpyxl.utils import get_column_letter

    formulas = list(formulas_sheet.iter_rows(min_row=1, min_col=1, values_only=True))
    out = []
    for r, cells in enumerate(values_sheet.iter_rows(min_row=1, min_col=1), start=1):
        row = []
        for c, cell in enumerate(cells, start=1):
            value = cell.value
            ref = f"{get_column_letter(c)}{r}"
            if getattr(cell, "data_type", None) == "e":
                value = UnreadCell(f"Excel error {value}", f"cell {ref} of sheet {values_sheet.title!r} holds the "
                                   f"Excel error {value} (allowed: a value, or a formula that computes one)")
            elif value is None:
                formula = formulas[r - 1][c - 1] if r <= len(formulas) and c <= len(formulas[r - 1]) else None
                if formula is not None:
                    value = _formula_cell(formula, ref, values_sheet.title)
            row.append(value)
        out.append(row)
    return out


def _formula_cell(formula, ref: str, sheet: str):
    """The value of a formula cell that has no stored result: the formula's value when it is plain arithmetic,
    else an :class:`UnreadCell` saying how to get the value stored."""
    text = formula if isinstance(formula, str) else getattr(formula, "text", None) or str(formula)
    if isinstance(formula, str) and formula.startswith("="):
        try:
            return arithmetic_formula_value(formula)
        except ValueError as err:
            why = str(err)
    else:
        why = "it is an array or data-table formula"
    text = text if text.startswith("=") else f"={text}"
    return UnreadCell(f"formula {text} (no stored value)",
                      f"cell {ref} of sheet {sheet!r} holds the formula {text} without a stored result (the "
                      f"workbook was saved by a program that does not compute formulas) and {why}; open and "
                      f"save the workbook in Excel or LibreOffice, which stores the computed values, or type "
                      f"the value (allowed without a stored result: arithmetic on numbers, + - * / ^ and "
                      f"parentheses)")


_FORMULA_CHARS = re.compile(r"^[0-9.eE+\-*/^() \t]*$")


def arithmetic_formula_value(formula: str):
    """The value of an Excel formula that is plain arithmetic on numbers (``=2000*1.1``, ``=(3+4)/2^3``), in
    Excel's order of operations; ValueError saying why for any other formula (cell references, functions,
    text), which only a spreadsheet program can compute.

    Parsed with :mod:`ast` (never evaluated as Python): ``^`` becomes ``**``; the two places where Python's
    order differs from Excel's (``-2^2`` is 4 in Excel, ``2^3^2`` is 64) are refused unless parentheses
    decide them.  The result is rounded to 15 significant digits, the precision Excel shows, so that
    ``=2000*1.1`` gives 2200 rather than 2200.0000000000005; a whole result is an int, as openpyxl reads a
    stored whole number."""
    body = formula[1:].strip() if formula.startswith("=") else formula.strip()
    if not body or not _FORMULA_CHARS.match(body) or "**" in body or "//" in body:
        raise ValueError("it is not plain arithmetic on numbers")
    source = body.replace("^", "**")
    try:
        tree = ast.parse(source, mode="eval")
        value = _arithmetic(tree.body, source)
    except SyntaxError:
        raise ValueError("it is not plain arithmetic on numbers") from None
    except ZeroDivisionError:
        raise ValueError("it divides by zero") from None
    except OverflowError:
        raise ValueError("its value is too large") from None
    except RecursionError:
        raise ValueError("it is nested too deeply for this reader") from None
    if not isinstance(value, float) or not math.isfinite(value):
        raise ValueError("its value is not a finite real number")
    value = float(f"{value:.15g}")
    return int(value) if value.is_integer() and abs(value) < 2.0 ** 53 else value


def _arithmetic(node, source: str) -> float:
    """The value of one node of an arithmetic formula's tree (numbers, + - * / **, unary + -)."""
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        return float(node.value)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        if isinstance(node.op, ast.USub) and _is_power(node.operand) and \
                not _parenthesized(node.operand, source, node.col_offset + 1):
            raise ValueError("it negates a power without parentheses, which this reader does not order as "
                             "Excel does (-2^2 is (-2)^2 = 4 in Excel): write (-2)^2 or -(2^2)")
        value = _arithmetic(node.operand, source)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)):
        if isinstance(node.op, ast.Pow) and _is_power(node.right) and \
                not _parenthesized(node.right, source, node.left.end_col_offset):
            raise ValueError("it chains powers without parentheses, which this reader does not order as Excel "
                             "does (2^3^2 is (2^3)^2 = 64 in Excel): write (2^3)^2 or 2^(3^2)")
        left, right = _arithmetic(node.left, source), _arithmetic(node.right, source)
        if isinstance(node.op, ast.Add):
            return left + right
        if isinstance(node.op, ast.Sub):
            return left - right
        if isinstance(node.op, ast.Mult):
            return left * right
        if isinstance(node.op, ast.Div):
            return left / right
        return left ** right
    raise ValueError("it is not plain arithmetic on numbers")


def _is_power(node) -> bool:
    return isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow)


def _parenthesized(node, source: str, after: int) -> bool:
    """Whether an opening parenthesis stands between ``after`` and ``node`` (a parenthesized node's offsets
    leave its parentheses out)."""
    return "(" in source[after:node.col_offset]


def _read_csv(path: Path) -> tuple[list[str], list[tuple[int, list]], dict]:
    with open(path, newline="", encoding="utf-8-sig") as handle:
        reader = csv.reader(handle)
        try:
            header = next(reader)
        except StopIteration:
            raise TableError(f"{path}: the file is empty (expected a header row with {CASE_ID})") from None
        body = []
        for cells in reader:
            body.append((reader.line_num, list(cells)))
    return [_cell_text(h) for h in header], body, {}


def read_case_table(path) -> CaseTable:
    """Read a case table (.xlsx or .csv); raises :class:`TableError` for table-level problems.

    Rows are not validated against the scene here (see :func:`landsurge.workflows.batch.prepare_cases`)."""
    path = Path(path)
    if not path.is_file():
        raise TableError(f"{path}: table file not found")
    suffix = path.suffix.lower()
    if suffix in (".xlsx", ".xlsm"):
        header, body, settings = _read_xlsx(path)
    elif suffix == ".csv":
        header, body, settings = _read_csv(path)
    else:
        raise TableError(f"{path}: unsupported table format {path.suffix!r} (use .xlsx or .csv)")

    # columns without a header must be empty
    while header and header[-1] is None:
        header.pop()
    for k, name in enumerate(header):
        if name is None and any(k < len(c) and _cell_text(c[k]) is not None for _, c in body):
            raise TableError(f"{path}: column {k + 1} has values but no header")
    if CASE_ID not in header:
        raise TableError(f"{path}: no {CASE_ID!r} column (header row: {', '.join(h for h in header if h)})")
    seen_labels = [h for h in header if h is not None]
    dup = sorted({h for h in seen_labels if seen_labels.count(h) > 1})
    if dup:
        raise TableError(f"{path}: column(s) {', '.join(dup)} appear more than once")

    specs = settable_columns()
    labels, paths = [], []
    for name in header:
        if name is None or name in (CASE_ID, BASE_SCENE):
            continue
        try:
            scene_path = resolve_column(name, specs)
        except TableError as err:
            raise TableError(f"{path}: {err}") from None
        if scene_path in paths:
            other = labels[paths.index(scene_path)]
            raise TableError(f"{path}: columns {other!r} and {name!r} both set {scene_path}")
        labels.append(name)
        paths.append(scene_path)

    if isinstance(settings.get(BASE_SCENE), UnreadCell):
        raise TableError(f"{path}: sheet {SETTINGS_SHEET}, {BASE_SCENE}: {settings[BASE_SCENE].reason}")
    default_base = _cell_text(settings.get(BASE_SCENE))
    rows: list[TableRow] = []
    ids: dict[str, int] = {}
    for number, cells in body:
        values = {name: (cells[k] if k < len(cells) else None) for k, name in enumerate(header) if name is not None}
        if all(_cell_text(v) is None for v in values.values()):
            continue  # blank row
        for name in (CASE_ID, BASE_SCENE):
            if isinstance(values.get(name), UnreadCell):
                raise TableError(f"{path}: row {number}, column {name}: {values[name].reason}")
        case_id = _cell_text(values.get(CASE_ID))
        if case_id is None:
            raise TableError(f"{path}: row {number}, column {CASE_ID}: empty (every case needs an id)")
        if not _CASE_ID_RE.match(case_id) or case_id.lower().split(".")[0] in _RESERVED_NAMES:
            raise TableError(f"{path}: row {number}, column {CASE_ID}: {case_id!r} is not usable as a folder "
                             f"name (allowed: letters, digits, _ . -, starting with a letter or digit, at most "
                             f"80 characters)")
        key = case_id.casefold()
        if key in ids:
            raise TableError(f"{path}: row {number}, column {CASE_ID}: duplicate case id {case_id!r} "
                             f"(also in row {ids[key]}); case ids must be unique")
        ids[key] = number
        base_text = _cell_text(values.get(BASE_SCENE)) or default_base
        if base_text is None:
            raise TableError(f"{path}: row {number}: no base scene (add a {BASE_SCENE!r} column, or a "
                             f"{SETTINGS_SHEET!r} sheet with a row '{BASE_SCENE} | scene.yaml')")
        base = Path(base_text).expanduser()
        if not base.is_absolute():
            base = path.parent / base
        base = base.resolve()
        if not base.is_file():
            where = f"row {number}, column {BASE_SCENE}" if _cell_text(values.get(BASE_SCENE)) else \
                f"sheet {SETTINGS_SHEET}, {BASE_SCENE}"
            raise TableError(f"{path}: {where}: base scene {base_text!r} not found (looked for {base})")
        rows.append(TableRow(row=number, case_id=case_id, base_scene=base,
                             cells={label: values.get(label) for label in labels}))
    if not rows:
        raise TableError(f"{path}: no cases (every row below the header is empty)")
    return CaseTable(path=path, labels=labels, paths=paths, rows=rows, settings=settings)


# ----------------------------------------------------------------------------- formatted workbooks
HEADER_FILL = "DDEBF7"
FAIL_FILL = "FFC7CE"
OK_FILL = "C6EFCE"


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _number_format(values: list) -> Optional[str]:
    present = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if not present or not all(_is_number(v) for v in present):
        return None
    if all(isinstance(v, (int, np.integer)) for v in present):
        return "0"
    return excel_number_format(np.asarray([float(v) for v in present], dtype=float))


def _display_width(value, number_format: Optional[str]) -> int:
    if value is None:
        return 0
    if number_format and _is_number(value):
        decimals = len(number_format.split(".")[1]) if "." in number_format else 0
        try:
            return len(f"{float(value):.{decimals}f}")
        except (OverflowError, ValueError):
            return 8
    return max((len(line) for line in str(value).splitlines()), default=0)


def _cell_value(value):
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (list, tuple, dict)):
        return yaml_value(value)
    return value


def write_sheet(sheet, header: list[str], rows: list[list], *, status_column: Optional[str] = None,
                max_width: int = 60) -> None:
    """Fill an openpyxl sheet: bold filled header frozen at A2, number formats per column, widths fitted
    to the content, and (when ``status_column`` is given) its cells red unless they say ``ok``."""
    from openpyxl.styles import Alignment, Font, PatternFill
    from openpyxl.utils import get_column_letter

    sheet.append(list(header))
    for row in rows:
        sheet.append([_cell_value(v) for v in row])
    bold = Font(bold=True)
    fill = PatternFill("solid", fgColor=HEADER_FILL)
    for cell in sheet[1]:
        cell.font = bold
        cell.fill = fill
        cell.alignment = Alignment(vertical="top")
    sheet.freeze_panes = "A2"
    for index, name in enumerate(header, start=1):
        column = [r[index - 1] if index - 1 < len(r) else None for r in rows]
        fmt = _number_format([_cell_value(v) for v in column])
        if fmt is not None:
            for (cell,) in sheet.iter_rows(min_row=2, min_col=index, max_col=index):
                cell.number_format = fmt
        width = max([len(str(name))] + [_display_width(_cell_value(v), fmt) for v in column])
        sheet.column_dimensions[get_column_letter(index)].width = min(max(width + 2, 8), max_width)
    if status_column is not None and status_column in header:
        index = header.index(status_column) + 1
        red = PatternFill("solid", fgColor=FAIL_FILL)
        green = PatternFill("solid", fgColor=OK_FILL)
        for (cell,) in sheet.iter_rows(min_row=2, min_col=index, max_col=index):
            if cell.value is None:
                continue
            cell.fill = green if cell.value == "ok" else red


def write_workbook(path, sheets: list[tuple[str, list[str], list[list], Optional[str]]]) -> Path:
    """Write sheets ``(name, header, rows, status_column)`` to ``path`` atomically."""
    from openpyxl import Workbook

    book = Workbook()
    book.remove(book.active)
    for name, header, rows, status in sheets:
        write_sheet(book.create_sheet(name), header, rows, status_column=status)
    with atomic_path(path) as tmp:
        book.save(tmp)
    return Path(path)


# ----------------------------------------------------------------------------- templates
COLUMNS_HEADER = ["column", "meaning", "unit", "allowed range", "default", "value in this scene", "how to write it"]


def columns_sheet_rows(scene_data: Optional[dict] = None, scene=None) -> list[list]:
    """Rows of the ``columns`` sheet: case_id, base_scene, the aliases, then every settable scene path.

    With the base ``scene`` (a valley scene), the allowed range of the fields its geometry limits is this
    scene's (:func:`scene_allowed_ranges`), the one a case's row is checked against."""
    rows = [
        [CASE_ID, "case name: unique, used as the case's folder name", "",
         "letters, digits, _ . - (start with a letter or digit), at most 80 characters", "required", None, "text"],
        [BASE_SCENE, "scene file the case starts from (relative paths: from the table's folder); or the "
         f"{SETTINGS_SHEET!r} sheet's {BASE_SCENE} row", "", "an existing scene file",
         f"the {SETTINGS_SHEET} sheet's value", None, "text"],
    ]
    specs = settable_columns()
    allowed = {path: spec.allowed for path, spec in specs.items()}
    if scene is not None:
        allowed.update(scene_allowed_ranges(scene, specs))
    for alias, target in ALIASES.items():
        spec = specs[target]
        rows.append([alias, f"alias of {target}: {spec.meaning}", spec.unit, allowed[target],
                     _cell_value(spec.default), _cell_value(lookup(scene_data or {}, target)), spec.how])
    for path, spec in specs.items():
        rows.append([path, spec.meaning, spec.unit, allowed[path], _cell_value(spec.default),
                     _cell_value(lookup(scene_data or {}, path)), spec.how])
    return rows


def _upper_bound(spec_path: str) -> Optional[float]:
    """The model's own upper bound (le or lt) of a scene field, None without one."""
    from landsurge.scenes.schema import Scene

    model, *parts = [Scene, *spec_path.split(".")]
    for part in parts[:-1]:
        model, _ = _unwrap_optional(model.model_fields[part].annotation)
    for item in model.model_fields[parts[-1]].metadata:
        for attr in ("le", "lt"):
            if getattr(item, attr, None) is not None:
                return float(getattr(item, attr))
    return None


def _bound(value: float, upper: bool) -> str:
    """A bound shown to 6 significant digits, rounded inwards (an upper bound down, a lower one up), so that the
    shown range never admits a value the check refuses."""
    text = f"{value:g}"
    if value and (float(text) > value if upper else float(text) < value):
        scale = 10.0 ** (5 - math.floor(math.log10(abs(value))))
        text = f"{(math.floor if upper else math.ceil)(value * scale) / scale:g}"
    return text


def scene_allowed_ranges(scene, specs: Optional[dict[str, ColumnSpec]] = None) -> dict[str, str]:
    """The 'allowed range' text of the fields a valley scene's geometry limits (its water level, the
    slide's start, the spacing, the gauges' x), from :func:`landsurge.scenes.checks.valley_ranges`, the ranges
    :func:`landsurge.scenes.checks.check_valley` checks; empty for a tank scene."""
    from landsurge.scenes.checks import DEPTH_PARTICLES, THICKNESS_PARTICLES, valley_ranges

    if scene.valley is None:
        return {}
    specs = specs or settable_columns()
    r = valley_ranges(scene)
    x0, x1 = r.profile_x_m
    out = {"valley.water_level_m": f"{_bound(r.lowest_z_m, False)} < value < {_bound(r.level_max_m, True)} for "
                                   f"this scene's profile (above its lowest point, below both of its ends)"}
    gauge = f"each x_m: {_bound(x0, False)} < x_m < {_bound(x1, True)} (inside this scene's profile)"
    if r.damping_start_x_m is not None:
        gauge += (f" and x_m <= {_bound(r.damping_start_x_m, True)} (before the damping zone of "
                  f"valley.absorbing_end)")
    out["gauges"] = f"{specs['gauges'].allowed}; {gauge}"
    bounds = [(r.dx_max_depth_m, f"{DEPTH_PARTICLES:g} particles in the {r.depth_m:g} m water depth, which "
                                 f"changes with valley.water_level_m")]
    if r.start_s_max_m is not None:
        out["slide.start_s_m"] = (f"0 <= value <= {_bound(r.start_s_max_m, True)} for this scene (the profile's "
                                  f"arc length {r.path_length_m:g} m less the slide's length {r.slide_length_m:g} m)")
        bounds.append((r.dx_max_thickness_m, f"{THICKNESS_PARTICLES:g} particles across the slide's "
                                             f"{r.slide_thickness_m:g} m thickness"))
    model_max = _upper_bound("resolution.dx_m")
    largest = min([b for b, _ in bounds] + ([model_max] if model_max is not None else []))
    null = "; null clears it" if specs["resolution.dx_m"].allowed.endswith("null clears it") else ""
    out["resolution.dx_m"] = (f"0 < value <= {_bound(largest, True)} for this scene (at least "
                              f"{'; '.join(why for _, why in bounds)}){null}")
    return out


def template_columns(scene) -> list[str]:
    data = scene.model_dump(mode="json")
    wanted = TEMPLATE_COLUMNS if scene.valley is not None else TEMPLATE_COLUMNS_TANK
    return [p for p in wanted if lookup(data, p) is not None]


def write_case_table(path, scene_file, columns: list[str], cases: list[dict], *, scene=None,
                     base_in_rows: bool = True, notes: Optional[list[tuple[str, Any]]] = None) -> Path:
    """Write a case table: ``cases`` (case_id, base_scene when ``base_in_rows``, ``columns``), ``columns``
    (every settable column documented) and ``settings`` (base_scene; ``notes`` as further rows).

    ``cases`` are mappings of column -> value (missing: blank).  A ``.csv`` path writes only the cases,
    with the base scene in every row."""
    from landsurge.scenes.loading import load_scene

    path = Path(path)
    scene_file = Path(scene_file)
    scene = scene if scene is not None else load_scene(scene_file)
    try:  # relative to the table's folder when the scene is near it, so the pair can be moved together
        base_text = os.path.relpath(scene_file.resolve(), path.parent.resolve())
    except ValueError:  # another drive (Windows)
        base_text = str(scene_file.resolve())
    if base_text.startswith(os.pardir + os.sep + os.pardir):
        base_text = str(scene_file.resolve())
    base_text = base_text.replace(os.sep, "/")
    if path.suffix.lower() == ".csv":
        header = [CASE_ID, BASE_SCENE, *columns]
        lines = [header] + [[case.get(CASE_ID), base_text, *(case.get(c) for c in columns)] for case in cases]
        import io

        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        for line in lines:
            writer.writerow(["" if v is None else _cell_value(v) for v in line])
        return atomic_write_text(path, buffer.getvalue())
    header = [CASE_ID] + ([BASE_SCENE] if base_in_rows else []) + list(columns)
    rows = [[case.get(CASE_ID)] + ([case.get(BASE_SCENE, base_text)] if base_in_rows else [])
            + [case.get(c) for c in columns] for case in cases]
    settings = [[BASE_SCENE, base_text]] + [[k, v] for k, v in (notes or [])]
    return write_workbook(path, [
        (CASES_SHEET, header, rows, None),
        (COLUMNS_SHEET, COLUMNS_HEADER, columns_sheet_rows(scene.model_dump(mode="json"), scene), None),
        (SETTINGS_SHEET, ["key", "value"], settings, None),
    ])


def write_template(scene_file, table_file) -> Path:
    """A ready table for ``scene_file``: one example row with the scene's values in the useful columns."""
    from landsurge.scenes.loading import load_scene

    scene = load_scene(scene_file)
    columns = template_columns(scene)
    data = scene.model_dump(mode="json")
    example = {CASE_ID: "case_01", **{c: lookup(data, c) for c in columns}}
    notes = [("note", "one row per case; an empty cell keeps the base scene's value; any scene path from "
                      "the 'columns' sheet (or an alias there) can be added as a column")]
    return write_case_table(table_file, scene_file, columns, [example], scene=scene, notes=notes)
