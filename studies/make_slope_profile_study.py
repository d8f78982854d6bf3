"""Write slope_profile_study.xlsx: eight variations of the reservoir landslide (reservoir_landslide.yaml).

Run from anywhere: ``python studies/make_slope_profile_study.py``; then ``landsurge batch
studies/slope_profile_study.xlsx`` (8 cases at dx = 1 m, about 4 minutes each on one core).

The slide's front starts 11.1 m up-slope of the water line in the base scene (``start_s_m`` 13.16 m, length
40 m: it reaches the water at t = 4 s).  Cases that lengthen or shorten the slide move its rear so the
front keeps that position; the high-water case starts the slide at the top of the bank, which leaves its
front dry.  A soil slide follows bends of radius >= 4 thicknesses (SOIL_RADIUS_OVER_THICKNESS); the
profile's 40 m bends allow soil slides up to 10 m thick, so no soil case is thicker.
"""
from pathlib import Path

from landsurge.scenes.loading import load_scene
from landsurge.workflows.table import write_case_table

HERE = Path(__file__).resolve().parent
BASE = HERE / "reservoir_landslide.yaml"
TABLE = HERE / "slope_profile_study.xlsx"

COLUMNS = ["description", "slide.kind", "slide.length_m", "slide.thickness_m", "slide.start_s_m",
           "slide.friction_angle_deg", "valley.water_level_m"]

CASES = [
    {"case_id": "base_soil", "description": "base: soil slide 40 m x 10 m, friction 12 deg, water 50 m"},
    {"case_id": "base_rigid", "description": "rigid block of the base slide's size", "slide.kind": "rigid"},
    {"case_id": "small_soil", "description": "smaller soil slide 30 m x 8 m (240 m^2), same front position",
     "slide.length_m": 30.0, "slide.thickness_m": 8.0, "slide.start_s_m": 23.16},
    {"case_id": "large_soil", "description": "longer soil slide 50 m x 10 m (500 m^2), same front position",
     "slide.length_m": 50.0, "slide.start_s_m": 3.16},
    {"case_id": "friction_08", "description": "soil slide, lower friction angle 8 deg", "slide.friction_angle_deg": 8.0},
    {"case_id": "friction_16", "description": "soil slide, higher friction angle 16 deg",
     "slide.friction_angle_deg": 16.0},
    {"case_id": "water_40", "description": "reservoir drawn down to 40 m (the slide enters on the steep bank)",
     "valley.water_level_m": 40.0},
    {"case_id": "water_56", "description": "reservoir raised to 56 m, slide starting at the top of the bank",
     "valley.water_level_m": 56.0, "slide.start_s_m": 0.0},
]


def main():
    scene = load_scene(BASE)
    write_case_table(TABLE, BASE, COLUMNS, CASES, scene=scene, base_in_rows=False,
                     notes=[("note", "variations of the reservoir landslide at the base scene's dx = 1 m; empty "
                                     "cells keep the base scene's value"),
                            ("run", "landsurge batch studies/slope_profile_study.xlsx")])
    print(f"wrote {TABLE} ({len(CASES)} cases)")


if __name__ == "__main__":
    main()
