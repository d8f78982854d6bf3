"""Tests for the output writers (files, VTK, plots) and the packaged validation data."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET

import matplotlib.colors
import matplotlib.image
import numpy as np
import openpyxl
import pytest

from landsurge.scenes import validation_data
from landsurge.output import files
from landsurge.reports import plots
from landsurge.output.vtk import VtkSeriesWriter

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


# ----------------------------------------------------------------------------- files


def _probe_columns(n: int = 50) -> dict[str, np.ndarray]:
    time_s = np.linspace(0.0, 2.0, n)
    return {
        "time_s": time_s,
        "P1_Pa": 3000.0 * np.sin(time_s) ** 2,
        "P2_Pa": 800.0 * time_s,
        "front_m": 0.6 + 0.5 * time_s,
    }


def _leftover_temp_files(folder) -> list[str]:
    return [p.name for p in folder.iterdir() if ".tmp" in p.name]


def test_atomic_write_text_creates_parents_and_replaces(tmp_path):
    target = tmp_path / "a" / "b" / "note.txt"
    files.atomic_write_text(target, "first\n")
    files.atomic_write_text(target, "second\n")
    assert target.read_text(encoding="utf-8") == "second\n"
    assert _leftover_temp_files(target.parent) == []


def test_atomic_write_bytes_roundtrip(tmp_path):
    target = tmp_path / "blob.bin"
    files.atomic_write_bytes(target, b"\x00\x01\x02")
    assert target.read_bytes() == b"\x00\x01\x02"


def test_atomic_path_failure_keeps_old_file_and_cleans_up(tmp_path):
    target = tmp_path / "keep.txt"
    files.atomic_write_text(target, "old")
    with pytest.raises(RuntimeError):
        with files.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash mid-write")
    assert target.read_text() == "old"
    assert _leftover_temp_files(tmp_path) == []


def test_write_summary_json_converts_numpy_and_non_finite(tmp_path):
    summary = {
        "zeta": np.float64(1.5),
        "count": np.int64(3),
        "flag": np.bool_(True),
        "series": np.array([1.0, np.nan, np.inf]),
        "nested": {"bad": float("nan"), "minus_inf": -np.inf, "tuple": (1, 2)},
        "out": tmp_path / "run",
    }
    path = tmp_path / "summary.json"
    files.write_summary_json(path, summary)
    text = path.read_text()
    loaded = json.loads(text)
    assert list(loaded) == list(summary)  # key order kept, not sorted
    assert loaded["zeta"] == 1.5 and loaded["count"] == 3 and loaded["flag"] is True
    assert loaded["series"] == [1.0, None, None]
    assert loaded["nested"] == {"bad": None, "minus_inf": None, "tuple": [1, 2]}
    assert loaded["out"] == str(tmp_path / "run")
    assert "NaN" not in text and "Infinity" not in text
    assert text.startswith('{\n  "zeta"')  # indent=2


def test_write_summary_json_rejects_unknown_objects(tmp_path):
    with pytest.raises(TypeError, match="object"):
        files.write_summary_json(tmp_path / "s.json", {"x": object()})


def test_write_timeseries_csv_roundtrip(tmp_path):
    columns = _probe_columns()
    csv_path, xlsx_path = files.write_timeseries(tmp_path, columns)
    assert csv_path == tmp_path / "timeseries.csv" and xlsx_path == tmp_path / "timeseries.xlsx"
    frame = files.read_timeseries(tmp_path)
    assert list(frame.columns) == list(columns)
    for name, values in columns.items():
        np.testing.assert_allclose(frame[name].to_numpy(), values, rtol=1e-12)
    assert _leftover_temp_files(tmp_path) == []


def test_write_timeseries_xlsx_formatting(tmp_path):
    columns = _probe_columns()
    _, xlsx_path = files.write_timeseries(tmp_path, columns)
    sheet = openpyxl.load_workbook(xlsx_path).active
    assert [cell.value for cell in sheet[1]] == list(columns)
    assert sheet.freeze_panes == "A2"
    assert sheet.max_row == len(columns["time_s"]) + 1
    widths = [sheet.column_dimensions[letter].width for letter in "ABCD"]
    assert all(width >= len(name) + 2 for width, name in zip(widths, columns))
    assert sheet["A2"].number_format == "0.0000"  # times up to 2 s
    assert sheet["B2"].number_format == "0.0"  # pressures up to ~2500 Pa
    assert sheet["C3"].value == pytest.approx(columns["P2_Pa"][1])


def test_excel_number_format_rules():
    assert files.excel_number_format(np.array([1, 2, 3])) == "0"
    assert files.excel_number_format(np.array([0.0, np.nan])) == "0.000"
    assert files.excel_number_format(np.array([12345.6])) == "0"
    assert files.excel_number_format(np.array([1e-9])) == "0.000000"


def test_write_timeseries_rejects_bad_columns(tmp_path):
    with pytest.raises(ValueError, match="time_s"):
        files.write_timeseries(tmp_path, {"P1_Pa": np.zeros(3), "time_s": np.zeros(3)})
    with pytest.raises(ValueError, match="P1_Pa"):
        files.write_timeseries(tmp_path, {"time_s": np.zeros(3), "P1_Pa": np.zeros(4)})


# ------------------------------------------------------------------------------- vtk


def _number_of_points(vtu_path) -> int:
    header = vtu_path.read_bytes().split(b"<AppendedData", 1)[0].decode("ascii")
    return int(re.search(r'NumberOfPoints="(\d+)"', header).group(1))


def _parse_pvd(pvd_path) -> list[tuple[float, str]]:
    root = ET.parse(pvd_path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [(float(ds.get("timestep")), ds.get("file")) for ds in root.iter("DataSet")]


def test_vtk_series_writes_frames_and_collection(tmp_path):
    writer = VtkSeriesWriter(tmp_path)
    sizes = [10, 12, 7]
    for frame, n in enumerate(sizes):
        xy = np.random.default_rng(frame).random((n, 2))
        writer.write(
            0.05 * frame,
            xy[:, 0],  # a strided, non-contiguous view
            xy[:, 1],
            {
                "pressure": np.linspace(0.0, 1.0, n, dtype=np.float32),
                "kind": np.arange(n, dtype=np.int64) % 3,
                "is_wall": np.arange(n) < 2,
                "velocity": xy[:, ::-1],
            },
        )
    entries = _parse_pvd(tmp_path / "particles.pvd")
    assert entries == [(0.0, "vtk/particles_00000.vtu"), (0.05, "vtk/particles_00001.vtu"),
                       (0.1, "vtk/particles_00002.vtu")]
    assert writer.files == [tmp_path / name for _, name in entries]
    assert writer.times == [0.0, 0.05, 0.1]
    for path, n in zip(writer.files, sizes):
        assert path.exists() and _number_of_points(path) == n
    header = writer.files[0].read_bytes().split(b"<AppendedData", 1)[0].decode("ascii")
    assert re.search(r'Name="pressure" NumberOfComponents="1" type="Float64"', header)
    assert re.search(r'Name="kind" NumberOfComponents="1" type="Int32"', header)
    assert re.search(r'Name="velocity" NumberOfComponents="3" type="Float64"', header)
    assert _leftover_temp_files(tmp_path) == [] and _leftover_temp_files(tmp_path / "vtk") == []


def test_vtk_pvd_readable_after_each_write(tmp_path):
    writer = VtkSeriesWriter(tmp_path, stem="fluid")
    writer.write(0.0, np.zeros(3), np.ones(3), {})
    assert _parse_pvd(tmp_path / "fluid.pvd") == [(0.0, "vtk/fluid_00000.vtu")]


@pytest.mark.parametrize(
    ("x", "y", "data", "match"),
    [
        (np.zeros(3), np.zeros(4), {}, "equal length"),
        (np.zeros(0), np.zeros(0), {}, "no particles"),
        (np.zeros(3), np.zeros(3), {"rho": np.zeros(4)}, "rho"),
        (np.zeros(3), np.zeros(3), {'a"b': np.zeros(3)}, "name"),
    ],
)
def test_vtk_rejects_bad_input(tmp_path, x, y, data, match):
    with pytest.raises(ValueError, match=match):
        VtkSeriesWriter(tmp_path).write(0.0, x, y, data)
    assert not (tmp_path / "particles.pvd").exists()


# ----------------------------------------------------------------------------- plots


def _assert_png_drawn(path, colour) -> None:
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    pixels = matplotlib.image.imread(path)[..., :3]
    assert pixels.std() > 0.05
    distance = np.abs(pixels - np.array(matplotlib.colors.to_rgb(colour))).max(axis=-1)
    assert (distance < 0.02).sum() > 50  # the line colour is actually drawn


def test_plot_probe_with_experiment(tmp_path):
    t = np.linspace(0.0, 2.0, 200)
    out = plots.plot_probe(
        t, 1000.0 * np.sin(3 * t) ** 2, name="P1", unit="Pa", out_png=tmp_path / "p1.png",
        experiment=(t[::10], 900.0 * np.sin(3 * t[::10]) ** 2), experiment_label="Buchner (2002)",
    )
    assert out == tmp_path / "p1.png"
    _assert_png_drawn(out, plots.SIMULATION_COLOR)
    height, width = matplotlib.image.imread(out).shape[:2]
    assert (width, height) == (7 * plots.DPI, 4 * plots.DPI)


def test_plot_probe_normalised_axes(tmp_path):
    """Both the simulated line and the experiment's points are drawn in the dimensionless units, under the
    dimensionless labels; the PNG is written where asked (its folder made)."""
    t = np.linspace(0.0, 1.5, 100)
    norm = {"time_factor": 4.04, "value_factor": 1 / 5886.0, "x_label": r"$t\sqrt{g/H}$", "y_label": r"$p/(\rho g H)$"}
    exp = (t[::10], 4000.0 * t[::10])
    fig = plots.probe_figure(t, 5000.0 * t, name="P1", unit="Pa", normalise=norm, experiment=exp)
    ax = fig.axes[0]
    line, points = ax.lines[0], ax.lines[1]
    assert np.allclose(line.get_xdata(), 4.04 * t) and np.allclose(line.get_ydata(), 5000.0 * t / 5886.0)
    assert np.allclose(points.get_xdata(), 4.04 * exp[0]) and np.allclose(points.get_ydata(), exp[1] / 5886.0)
    assert ax.get_xlabel() == norm["x_label"] and ax.get_ylabel() == norm["y_label"]
    assert ax.get_xlim()[1] >= 4.04 * 1.5 - 1e-9
    out = plots.plot_probe(t, 5000.0 * t, name="P1", unit="Pa", out_png=tmp_path / "sub" / "p1_nd.png",
                           normalise=norm)
    _assert_png_drawn(out, plots.SIMULATION_COLOR)


def test_plot_probe_rejects_unknown_normalise_key(tmp_path):
    with pytest.raises(ValueError, match="time_scale"):
        plots.plot_probe(np.zeros(2), np.zeros(2), name="P1", unit="Pa",
                         out_png=tmp_path / "x.png", normalise={"time_scale": 2.0})


def test_plot_timeseries_grid(tmp_path):
    out = plots.plot_timeseries_grid(_probe_columns(), tmp_path / "grid.png", title="dam break")
    _assert_png_drawn(out, plots.SIMULATION_COLOR)


def test_plot_timeseries_grid_needs_signal(tmp_path):
    with pytest.raises(ValueError, match="time_s"):
        plots.plot_timeseries_grid({"time_s": np.zeros(3)}, tmp_path / "g.png")


def test_column_label():
    assert plots.column_label("P1_Pa") == "P1 [Pa]"
    assert plots.column_label("front_m") == "front [m]"
    assert plots.column_label("kinetic_energy") == "kinetic_energy"


# ------------------------------------------------------------------- validation data


def test_list_datasets_matches_folder():
    names = validation_data.list_datasets()
    assert "buchner_2002_pressure_P1.csv" in names and "koshizuka_oka_1996_front.csv" in names
    # the laboratory records of a slide's waves and of solitary-wave run-up (issue 22), their headers kept
    assert {"zhou_teng_2010_caseB_slide.csv", "zhou_teng_2010_caseB_gauges.csv", "synolakis_1987_runup.csv",
            "synolakis_1987_profiles.csv"} <= set(names)
    assert "NTHMP" in validation_data.dataset_header("zhou_teng_2010_caseB_gauges")
    assert names == sorted(p.name for p in validation_data.data_dir().glob("*.csv"))


@pytest.mark.parametrize("name", validation_data.list_datasets())
def test_every_dataset_loads_with_header(name):
    frame = validation_data.load_dataset(name)
    assert len(frame) >= 5
    header = validation_data.dataset_header(name)
    assert header and not header.startswith("#")
    assert not any(str(column).startswith("#") for column in frame.columns)


def test_buchner_p1_columns():
    frame = validation_data.load_dataset("buchner_2002_pressure_P1")
    assert list(frame.columns) == ["t_sqrt_g_over_H", "p_over_rho_g_H"]
    assert "Buchner" in validation_data.dataset_header("buchner_2002_pressure_P1.csv")


def test_martin_moyce_table2_point():
    frame = validation_data.load_dataset("martin_moyce_1952_front_n2sq2_table2.csv")
    row = frame.loc[np.isclose(frame["T_front"], 0.84)]
    assert row["Z"].tolist() == [pytest.approx(1.22)]


def test_experiment_series_scales_sorts_and_drops_nan():
    t, v = validation_data.experiment_series(
        "martin_moyce_1952_front_n2sq1.csv", "T_front_trixi", "Z", time_factor=2.0, value_factor=0.5,
    )
    raw = validation_data.load_dataset("martin_moyce_1952_front_n2sq1.csv")
    assert len(t) == raw["T_front_trixi"].notna().sum() < len(raw)
    assert t.dtype == v.dtype == np.float64
    assert np.all(np.diff(t) >= 0) and not np.isnan(t).any()
    assert t[0] == pytest.approx(2 * 0.43012) and v[0] == pytest.approx(0.5 * 1.11)


def test_experiment_series_where_filter():
    t, z = validation_data.experiment_series(
        "koshizuka_oka_1996_front.csv", "T", "Z", where={"kind": "experiment"},
    )
    frame = validation_data.load_dataset("koshizuka_oka_1996_front.csv")
    assert len(t) == (frame["kind"] == "experiment").sum() < len(frame)
    assert t[0] == 0.0 and z[0] == pytest.approx(1.0) and t[-1] == pytest.approx(3.096)


def test_experiment_series_missing_column_names_file_and_columns():
    with pytest.raises(ValueError, match=r"buchner_2002_pressure_P1\.csv.*t_sqrt_g_over_H"):
        validation_data.experiment_series("buchner_2002_pressure_P1", "time", "p_over_rho_g_H")


def test_experiment_series_empty_filter_lists_values():
    with pytest.raises(ValueError, match=r"koshizuka_oka_1996_front\.csv.*MPS_simulation"):
        validation_data.experiment_series("koshizuka_oka_1996_front", "T", "Z", where={"kind": "mps"})


def test_unknown_dataset_lists_available():
    with pytest.raises(FileNotFoundError, match=r"no_such_data.*buchner_2002_pressure_P1\.csv"):
        validation_data.load_dataset("no_such_data")
    with pytest.raises(FileNotFoundError):
        validation_data.dataset_header("../README.md")


def test_probe_plot_overlays_every_experiment_of_a_probe(tmp_path):
    """Martin & Moyce's scene lists two data sets for its front probe: both appear (red markers for the second)."""
    import json
    from pathlib import Path

    import matplotlib.image as mpimg

    from landsurge.reports.probe_plots import plot_probes
    from landsurge.scenes.loading import load_scene

    scene = load_scene(Path(__file__).resolve().parent.parent / "studies" / "dam_break_martin_moyce.yaml")
    (tmp_path / "scene.json").write_text(json.dumps(scene.model_dump(mode="json")))
    t = np.linspace(0.0, 0.18, 50)
    files.write_timeseries(tmp_path, {"time_s": t, "front_m": 0.05715 * (1.0 + 15.0 * t)})
    (png,) = plot_probes(tmp_path)
    image = mpimg.imread(png)[..., :3]
    red = (image[..., 0] > 0.75) & (image[..., 1] < 0.3) & (image[..., 2] < 0.3)
    assert red.sum() > 50


def test_probe_axes_name_the_experiments_own_length_scale():
    """Zhou's data are scaled by the water height H (the column is 2H long), Martin & Moyce's by the column
    width a: the axes say so, with the same factors as the data files' headers."""
    import math
    from pathlib import Path

    from landsurge.reports.probe_plots import scalings
    from landsurge.scenes.loading import load_scene

    studies = Path(__file__).resolve().parent.parent / "studies"
    zhou = load_scene(studies / "dam_break_zhou.yaml")
    tf, vf, tl, vl = scalings(zhou.experiments[0], zhou)
    assert (tl, vl) == ("t sqrt(g/H)  (H = 0.6 m)", "p / (rho g H)")
    assert tf == pytest.approx(math.sqrt(9.81 / 0.6)) and vf == pytest.approx(1.0 / (1000.0 * 9.81 * 0.6))
    mm = load_scene(studies / "dam_break_martin_moyce.yaml")
    tf, vf, tl, vl = scalings(mm.experiments[0], mm)
    assert (tl, vl) == ("t sqrt(2g/a)  (a = 0.05715 m)", "x / a")
    assert tf == pytest.approx(math.sqrt(2.0 * 9.81 / 0.05715)) and vf == pytest.approx(1.0 / 0.05715)
