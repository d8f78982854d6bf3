"""A scene's slide and ground as the landslide package's objects: the ground path of the valley's model profile
and the slide body on it.  Used by the coupled run, the screening, the reports and the memory checks alike."""
from __future__ import annotations

from landsurge.landslide.body import SlideBody
from landsurge.landslide.path import GroundPath
from landsurge.scenes.schema import Scene, SlideConfig


def make_path(scene: Scene) -> GroundPath:
    return GroundPath(scene.valley.model_profile_m, scene.valley.corner_radius_m)


def make_body(scene: Scene, path: GroundPath) -> SlideBody:
    sl = scene.slide
    return SlideBody(slide_shape(sl), path, kind=sl.kind, density_kgm3=sl.density_kgm3,
                     water_level_m=scene.valley.water_level_m, water_density_kgm3=scene.water.density_kgm3,
                     gravity_mps2=scene.gravity_mps2, n_slices=sl.slices)


def slide_shape(slide: SlideConfig):
    """The slide's cross-section (landslide.body.SlideShape) from its scene block."""
    from landsurge.landslide.body import SlideShape

    if slide.shape == "rectangle":
        return SlideShape.rectangle(slide.length_m, slide.thickness_m)
    if slide.shape == "wedge":
        return SlideShape.wedge(slide.length_m, slide.thickness_m, slide.apex_fraction)
    return SlideShape.polygon(slide.vertices_m)
