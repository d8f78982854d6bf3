"""Pressure probes: a point, or a sensor face whose reading is the mean pressure over it.

Oracles: the hydrostatic start, p = rho g (H - y), whose mean over a face on the side wall is the pressure at
the face's centre and on the bed rho g H; the face reading equals the mean of point readings at the face's points
(a naive reference); bad faces are refused while loading, naming the field.
"""
import math

import numpy as np
import pytest
import yaml

from conftest import STUDIES
from landsurge.scenes.loading import load_scene, scene_from_dict
from landsurge.scenes.schema import SceneError
from landsurge.runs.simulation import Simulation, sensor_face_points
from landsurge.workflows.validate import validation_scene

RHO_G = 1000.0 * 9.81


def still_tank(probes, dx=0.05):
    data = yaml.safe_load((STUDIES / "still_tank.yaml").read_text())
    data["resolution"] = {"dx_m": dx}
    data["probes"] = probes
    data["output"] = {"snapshot_interval_s": None}
    return scene_from_dict(data, "still_tank (test)")


def sample(scene):
    """The probes' readings on the hydrostatic start, its pressures evaluated."""
    sim = Simulation(scene)
    sim.solver.refresh_pressure()
    return sim.sample_probes()


def test_face_points_are_midpoints_half_a_spacing_apart_or_closer():
    scene = still_tank([{"name": "S", "kind": "pressure", "x_m": 2.0, "y_m": 0.115, "face_m": 0.09,
                         "face_axis": "y"}], dx=0.015)
    points = np.array(sensor_face_points(scene.probes[0], 0.015))
    assert len(points) == 12 and np.all(points[:, 0] == 2.0)
    ys = points[:, 1]
    assert ys.mean() == pytest.approx(0.115)
    assert np.diff(ys) == pytest.approx(np.full(11, 0.0075))
    assert ys.min() == pytest.approx(0.115 - 0.045 + 0.00375) and ys.max() == pytest.approx(0.115 + 0.045 - 0.00375)
    # a point probe is read at its point only; a face shorter than half a spacing still takes two points
    point = still_tank([{"name": "P", "kind": "pressure", "x_m": 1.0, "y_m": 0.0}]).probes[0]
    assert sensor_face_points(point, 0.05) == [(1.0, 0.0)]
    short = still_tank([{"name": "Q", "kind": "pressure", "x_m": 1.0, "y_m": 0.0, "face_m": 0.01,
                         "face_axis": "x"}]).probes[0]
    assert [p[0] for p in sensor_face_points(short, 0.05)] == pytest.approx([0.9975, 1.0025])


def test_a_face_reads_the_mean_hydrostatic_pressure_over_it():
    faces = [
        {"name": "wall", "kind": "pressure", "x_m": 2.0, "y_m": 0.5, "face_m": 0.3, "face_axis": "y"},
        {"name": "centre", "kind": "pressure", "x_m": 2.0, "y_m": 0.5},
        {"name": "bed", "kind": "pressure", "x_m": 1.0, "y_m": 0.0, "face_m": 0.4, "face_axis": "x"},
    ]
    scene = still_tank(faces)
    values = sample(scene)
    # the analytic mean of rho g (H - y) over the wall face is the centre's rho g 0.5; over the bed rho g H
    assert values["wall_Pa"] == pytest.approx(RHO_G * 0.5, rel=0.01)
    assert values["bed_Pa"] == pytest.approx(RHO_G * 1.0, rel=0.01)
    assert values["wall_Pa"] == pytest.approx(values["centre_Pa"], rel=0.005)
    # naive reference: the mean of point probes at the face's points
    for probe in (scene.probes[0], scene.probes[2]):
        points = sensor_face_points(probe, scene.resolution.dx_m)
        reference = still_tank([{"name": f"p{k}", "kind": "pressure", "x_m": x, "y_m": y}
                                for k, (x, y) in enumerate(points)])
        readings = sample(reference)
        assert values[f"{probe.name}_Pa"] == pytest.approx(np.mean(list(readings.values())), rel=1e-12)


def test_a_face_above_the_water_reads_its_wet_part_only():
    # a face from 0.9 to 1.1 m on the side wall: its upper half is dry (reads 0), so the mean is about half the
    # lower half's mean pressure rho g 0.05
    scene = still_tank([{"name": "edge", "kind": "pressure", "x_m": 2.0, "y_m": 1.0, "face_m": 0.2,
                         "face_axis": "y"}])
    value = sample(scene)["edge_Pa"]
    assert 0.0 < value < RHO_G * 0.05


@pytest.mark.parametrize("probe, message", [
    ({"name": "S", "kind": "pressure", "x_m": 2.0, "y_m": 0.5, "face_m": 0.1},
     "a sensor face (face_m > 0) needs face_axis"),
    ({"name": "S", "kind": "front", "face_m": 0.1, "face_axis": "x"}, "face_m is for pressure probes only"),
    ({"name": "S", "kind": "pressure", "x_m": 2.0, "y_m": 0.5, "face_m": -0.1, "face_axis": "y"},
     "probes.0.face_m"),
    ({"name": "S", "kind": "pressure", "x_m": 2.0, "y_m": 0.03, "face_m": 0.1, "face_axis": "y"},
     "field probes.0.face_m: the face -0.02 to 0.08 m along y leaves the tank (allowed 0 to 1.5 m)"),
    ({"name": "S", "kind": "pressure", "x_m": 1.95, "y_m": 0.0, "face_m": 0.2, "face_axis": "x"},
     "field probes.0.face_m: the face 1.85 to 2.05 m along x leaves the tank (allowed 0 to 2 m)"),
])
def test_bad_faces_are_refused_naming_the_field(tmp_path, probe, message):
    data = yaml.safe_load((STUDIES / "still_tank.yaml").read_text())
    data["probes"] = [probe]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert "bad.yaml" in str(err.value) and message in str(err.value), str(err.value)


def test_the_zhou_validation_reads_p1_at_its_point_and_as_adami_et_al_placed_it():
    shipped = load_scene(STUDIES / "dam_break_zhou.yaml")
    assert [p.name for p in shipped.probes] == ["P1", "P2", "front"]  # the study's probes are the issue's
    scene = validation_scene("dam_break_zhou", path=STUDIES / "dam_break_zhou.yaml")
    probes = {p.name: p for p in scene.probes}
    assert probes["P1"].face_m == 0.0 and (probes["P1"].x_m, probes["P1"].y_m) == (3.22, 0.160)
    shifted = probes["P1_adami"]
    assert shifted.face_axis == "y" and shifted.face_m == 0.09 and shifted.x_m == 3.22
    assert math.isclose(shifted.y_m + 0.5 * shifted.face_m, 0.160)
    overlays = {e.probe: e for e in scene.experiments}
    assert overlays["P1_adami"].dataset == overlays["P1"].dataset
    assert scene.model_dump(exclude={"probes", "experiments"}) == shipped.model_dump(exclude={"probes", "experiments"})
