"""The checks a scene passes after its schema, before anything is built: a tank's water, probes and spacing
(:func:`check_geometry`), a valley's profile, water, slide, gauges and spacing (:func:`check_valley`, its
ranges :func:`valley_ranges`, which the case-table template also states) and a prescribed motion's file
(:func:`check_prescribed_file`); the memory check (:mod:`landsurge.scenes.limits`) runs from them."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from landsurge.scenes.schema import Scene, SceneError, SlideConfig
from landsurge.scenes.slide import slide_shape


def check_geometry(scene: Scene, source: str) -> None:
    """Water inside the tank, probes inside, and a spacing fine enough for every water block."""
    from landsurge.scenes.limits import check_memory

    tank = scene.tank
    dx = scene.resolution.dx_m
    for k, block in enumerate(scene.water.blocks):
        where = f"{source}: field water.blocks.{k}"
        if block.x_min_m < 0.0 or block.x_max_m > tank.length_m + 1e-12:
            raise SceneError(f"{where}: x range [{block.x_min_m}, {block.x_max_m}] m lies outside the tank "
                             f"(allowed 0 <= x_min_m < x_max_m <= tank.length_m = {tank.length_m})")
        if block.y_min_m < 0.0 or block.y_max_m > tank.height_m + 1e-12:
            raise SceneError(f"{where}: y range [{block.y_min_m}, {block.y_max_m}] m lies outside the tank "
                             f"(allowed 0 <= y_min_m < y_max_m <= tank.height_m = {tank.height_m})")
        thinnest = min(block.x_max_m - block.x_min_m, block.y_max_m - block.y_min_m)
        if thinnest < 4.0 * dx:
            raise SceneError(f"{source}: field resolution.dx_m: {dx} m is too coarse for water block {k} "
                             f"({thinnest:g} m thin); allowed dx_m <= {thinnest / 4.0:g} m (at least 4 particles across)")
    if scene.time.output_interval_s > scene.time.t_end_s:
        raise SceneError(f"{source}: field time.output_interval_s: {scene.time.output_interval_s} s exceeds "
                         f"time.t_end_s = {scene.time.t_end_s} s (allowed 0 < output_interval_s <= t_end_s)")
    if scene.time.stop != "t_end":
        raise SceneError(f"{source}: field time.stop: {scene.time.stop!r} is for valley scenes (a slide's wave and "
                         f"its run-up); a tank scene runs to time.t_end_s (allowed: t_end)")
    names = set()
    for k, probe in enumerate(scene.probes):
        if probe.name in names:
            raise SceneError(f"{source}: field probes.{k}.name: duplicate probe name {probe.name!r}")
        names.add(probe.name)
        if probe.x_m is not None and not (0.0 <= probe.x_m <= tank.length_m):
            raise SceneError(f"{source}: field probes.{k}.x_m: {probe.x_m} m outside the tank "
                             f"(allowed 0 to {tank.length_m} m)")
        if probe.y_m is not None and not (0.0 <= probe.y_m <= tank.height_m):
            raise SceneError(f"{source}: field probes.{k}.y_m: {probe.y_m} m outside the tank "
                             f"(allowed 0 to {tank.height_m} m)")
        if probe.face_m > 0.0:
            centre, extent = (probe.y_m, tank.height_m) if probe.face_axis == "y" else (probe.x_m, tank.length_m)
            lo, hi = centre - 0.5 * probe.face_m, centre + 0.5 * probe.face_m
            if lo < 0.0 or hi > extent:
                raise SceneError(f"{source}: field probes.{k}.face_m: the face {lo:g} to {hi:g} m along "
                                 f"{probe.face_axis} leaves the tank (allowed 0 to {extent:g} m)")
    for k, exp in enumerate(scene.experiments):
        if exp.probe not in names:
            raise SceneError(f"{source}: field experiments.{k}.probe: no probe named {exp.probe!r} "
                             f"(probes: {', '.join(sorted(names)) or 'none'})")
    check_memory(scene, source)


# over a concave bend of radius R a soil layer at height eta moves out to eta' = 2 eta / (1 + sqrt(1 - 2 eta/R))
# (area kept); at R = 4 thicknesses its top stretches by 17 %, at R = 2 by 60 %, which opens its boundary
# particle rows and let water in (a 0.35 m soil wedge on a 0.75 m bend, dx = 0.05 m)
SOIL_RADIUS_OVER_THICKNESS = 4.0


#: particles a valley scene needs at least in its water depth and across its slide's thickness
DEPTH_PARTICLES = 4.0
THICKNESS_PARTICLES = 2.0


@dataclass(frozen=True)
class ValleyRanges:
    """The allowed ranges of a valley scene's fields that its geometry sets, computed in one place:
    :func:`check_valley` enforces them and the case-table template (``landsurge template``) states them."""

    lowest_z_m: float                  # the profile's lowest ground point: water_level_m lies above it
    end_z_m: tuple[float, float]       # z of the profile's two ends: water_level_m lies below both
    profile_x_m: tuple[float, float]   # x of the profile's two ends: a gauge lies strictly between them
    damping_start_x_m: Optional[float]  # with an absorbing end, a gauge lies at or before its damping zone
    path_length_m: float               # arc length of the ground path (fillets included)
    depth_m: float                     # still-water depth at the scene's level
    slide_length_m: Optional[float]    # length of the slide's base along the ground
    slide_thickness_m: Optional[float]

    @property
    def level_max_m(self) -> float:
        """water_level_m < this: the lower end of the profile, so that the banks hold the water."""
        return min(self.end_z_m)

    @property
    def start_s_max_m(self) -> Optional[float]:
        """slide.start_s_m <= this: the slide's front stays on the profile (negative: the slide does not fit)."""
        return None if self.slide_length_m is None else self.path_length_m - self.slide_length_m

    @property
    def dx_max_depth_m(self) -> float:
        """resolution.dx_m <= this: at least DEPTH_PARTICLES particles in the water depth."""
        return self.depth_m / DEPTH_PARTICLES

    @property
    def dx_max_thickness_m(self) -> Optional[float]:
        """resolution.dx_m <= this: at least THICKNESS_PARTICLES particles across the slide."""
        return None if self.slide_thickness_m is None else self.slide_thickness_m / THICKNESS_PARTICLES


def valley_ranges(scene: Scene, path=None, shape=None) -> ValleyRanges:
    """The geometric ranges of a valley scene (``path``: its GroundPath, ``shape``: its slide's SlideShape,
    built here when not given)."""
    from landsurge.landslide.path import GroundPath

    valley = scene.valley
    if path is None:
        path = GroundPath(valley.profile_m, valley.corner_radius_m)
    if shape is None and scene.slide is not None:
        shape = slide_shape(scene.slide)
    xs = [float(x) for x, _ in valley.profile_m]
    zs = [float(z) for _, z in valley.profile_m]
    end = valley.absorbing_end
    return ValleyRanges(lowest_z_m=min(zs), end_z_m=(zs[0], zs[-1]), profile_x_m=(xs[0], xs[-1]),
                        damping_start_x_m=None if end is None else float(end.damping_start_x_m),
                        path_length_m=float(path.length_m), depth_m=float(valley.water_level_m - min(zs)),
                        slide_length_m=None if shape is None else float(shape.length_m),
                        slide_thickness_m=None if shape is None else float(shape.thickness_m))


def check_valley(scene: Scene, source: str) -> None:
    """Profile usable as a path, water held between its banks, slide on the profile and resolvable, and a
    prescribed-motion file that reads and keeps the slide on the profile."""
    from landsurge.landslide.path import GroundPath, PathError
    from landsurge.scenes.limits import check_memory

    valley = scene.valley
    dx = scene.resolution.dx_m
    try:
        path = GroundPath(valley.profile_m, valley.corner_radius_m)
    except PathError as err:
        raise SceneError(f"{source}: field valley.profile_m: {err}") from None
    slide = scene.slide
    shape = slide_shape(slide) if slide is not None else None
    ranges = valley_ranges(scene, path, shape)
    level = valley.water_level_m
    low, (z_first, z_last) = ranges.lowest_z_m, ranges.end_z_m
    if not (low < level < ranges.level_max_m):
        raise SceneError(f"{source}: field valley.water_level_m: {level} m must lie above the lowest ground point "
                         f"({low:g} m) and below both ends of the profile ({z_first:g} m, {z_last:g} m), so that "
                         f"the banks hold the water (allowed {low:g} < water_level_m < {ranges.level_max_m:g})")
    depth = ranges.depth_m
    end = valley.absorbing_end
    x_first, x_last = ranges.profile_x_m
    if end is not None:
        if not (x_first < end.damping_start_x_m and end.x_m < x_last):
            raise SceneError(f"{source}: field valley.absorbing_end: the damping zone [{end.damping_start_x_m:g}, "
                             f"{end.x_m:g}] m must lie inside the profile (allowed {x_first:g} < x_m - "
                             f"damping_length_m and x_m < {x_last:g})")
        if end.active and level - valley.end_bed_z_m < 4.0 * dx:
            raise SceneError(f"{source}: field valley.absorbing_end.active: the water at x_m = {end.x_m:g} m is "
                             f"{max(level - valley.end_bed_z_m, 0.0):g} m deep; an absorbing piston needs at least 4 "
                             f"particle spacings of water against it (allowed: x_m where the bed lies below "
                             f"{level - 4.0 * dx:g} m)")
        if end.damping_length_m < 10.0 * dx:
            raise SceneError(f"{source}: field valley.absorbing_end.damping_length_m: {end.damping_length_m:g} m is "
                             f"under 10 particle spacings; allowed >= {10.0 * dx:g} m (a shorter zone reflects)")
        for k, gauge in enumerate(scene.gauges):
            if gauge.x_m > ranges.damping_start_x_m:
                raise SceneError(f"{source}: field gauges.{k}.x_m: {gauge.x_m:g} m lies in or beyond the damping zone "
                                 f"of valley.absorbing_end (allowed x_m <= {ranges.damping_start_x_m:g})")
    if dx > ranges.dx_max_depth_m:
        raise SceneError(f"{source}: field resolution.dx_m: {dx} m is too coarse for {depth:g} m of water; "
                         f"allowed dx_m <= {ranges.dx_max_depth_m:g} m (at least {DEPTH_PARTICLES:g} particles in "
                         f"the depth)")
    for k, gauge in enumerate(scene.gauges):
        if not (x_first < gauge.x_m < x_last):
            raise SceneError(f"{source}: field gauges.{k}.x_m: {gauge.x_m} m outside the profile "
                             f"(allowed {x_first:g} < x_m < {x_last:g})")
    names = [g.name for g in scene.gauges]
    if len(set(names)) != len(names):
        raise SceneError(f"{source}: field gauges: duplicate gauge names {names}")
    if scene.time.output_interval_s > scene.time.t_end_s:
        raise SceneError(f"{source}: field time.output_interval_s: {scene.time.output_interval_s} s exceeds "
                         f"time.t_end_s = {scene.time.t_end_s} s (allowed 0 < output_interval_s <= t_end_s)")
    wave = valley.initial_wave
    if wave is not None:
        from landsurge.scenes.initial_wave import placement_problem

        problem = placement_problem(valley.model_profile_m, valley.water_level_m, wave.height_m, wave.crest_x_m)
        if problem:
            raise SceneError(f"{source}: field valley.initial_wave: {problem}")
    if slide is None:
        check_memory(scene, source, path)
        return
    if shape.area_m2 <= 0.0 or abs(float(min(shape.eta))) > 1e-9:
        raise SceneError(f"{source}: field slide.vertices_m: the polygon needs a positive area and its base on eta = 0 "
                         f"(lowest eta {min(shape.eta):g})")
    if ranges.start_s_max_m < 0.0:
        field = "slide.vertices_m" if slide.shape == "polygon" else "slide.length_m"
        raise SceneError(f"{source}: field {field}: the slide does not fit on the profile: its base is "
                         f"{shape.length_m:g} m long, {-ranges.start_s_max_m:g} m longer than the profile's arc length "
                         f"of {path.length_m:g} m (allowed: a base at most {path.length_m:g} m long, or a longer "
                         f"profile)")
    if valley.absorbing_end is not None:
        front_x = float(path.point(slide.start_s_m + shape.length_m)[0])
        x_damp = valley.absorbing_end.damping_start_x_m
        if front_x >= x_damp:
            raise SceneError(f"{source}: field valley.absorbing_end.x_m: the slide starts at x = {front_x:g} m, in or "
                             f"beyond the damping zone (from x = {x_damp:g} m); move the end further out")
    if slide.start_s_m > ranges.start_s_max_m:
        raise SceneError(f"{source}: field slide.start_s_m: {slide.start_s_m} m puts the slide's front beyond the "
                         f"end of the profile (allowed 0 <= start_s_m <= {ranges.start_s_max_m:g} m: the profile's "
                         f"arc length {path.length_m:g} m less the slide's length {shape.length_m:g} m)")
    if dx > ranges.dx_max_thickness_m:
        raise SceneError(f"{source}: field resolution.dx_m: {dx} m is too coarse for a slide {shape.thickness_m:g} m "
                         f"thick; allowed dx_m <= {ranges.dx_max_thickness_m:g} m (at least {THICKNESS_PARTICLES:g} "
                         f"particles across)")
    kinked = path.has_kinks  # a kink without a fillet is a bend of radius 0
    tightest = 0.0 if kinked else path.min_radius_m
    if slide.kind == "soil" and tightest < SOIL_RADIUS_OVER_THICKNESS * shape.thickness_m:
        raise SceneError(f"{source}: field valley.corner_radius_m: a soil slide {shape.thickness_m:g} m thick needs "
                         f"bends of radius >= {SOIL_RADIUS_OVER_THICKNESS * shape.thickness_m:g} m "
                         f"({SOIL_RADIUS_OVER_THICKNESS:g} thicknesses) to follow the ground without folding; "
                         f"the tightest bend is {tightest:g} m{' (a kink without a fillet)' if kinked else ''} "
                         f"(raise corner_radius_m, or lengthen the profile's segments)")
    if slide.mode == "prescribed":
        check_prescribed_file(slide, ranges, source)
    check_memory(scene, source, path)


def check_prescribed_file(slide: SlideConfig, ranges: ValleyRanges, source: str) -> None:
    """The prescribed-motion file exists, reads as a motion (its columns, numbers, increasing times) and keeps
    the slide on the profile; any problem is a SceneError naming the scene, the field and the file's row or
    column, so that a run never starts (and writes nothing) with a file it cannot use."""
    from landsurge.landslide.prescribed import PrescribedMotion

    spec = slide.prescribed
    where = f"{source}: field slide.prescribed.file"
    p = Path(spec.file)
    if not p.is_file():
        raise SceneError(f"{where}: {p} not found")
    try:
        motion = PrescribedMotion.from_file(p, spec.time_column, spec.position_column, spec.stop_duration_s)
    except ValueError as err:
        raise SceneError(f"{where}: {err}") from None
    # the file gives the distance travelled from slide.start_s_m (landsurge.runs.coupling.make_dynamics)
    travel = motion.positions_m
    rows = motion.rows
    low, high = int(travel.argmin()), int(travel.argmax())
    if slide.start_s_m + travel[low] < 0.0:
        raise SceneError(f"{where}: {p}: row {rows[low]}: column {spec.position_column!r} value {travel[low]:g} m "
                         f"moves the slide's rear behind the start of the profile (allowed {spec.position_column} >= "
                         f"-slide.start_s_m = {-slide.start_s_m:g} m)")
    if spec.stop_duration_s is not None and slide.start_s_m + motion.final_position_m > ranges.start_s_max_m:
        raise SceneError(f"{where}: {p}: the stop after the last sample (slide.prescribed.stop_duration_s = "
                         f"{spec.stop_duration_s:g} s at {motion.end_speed_mps:.3g} m/s) moves the slide {motion.final_position_m - travel[-1]:.3g} m "
                         f"further, its front beyond the end of the profile (allowed: a travel of at most "
                         f"{ranges.start_s_max_m - slide.start_s_m:g} m; shorten the stop)")
    if slide.start_s_m + travel[high] > ranges.start_s_max_m:
        raise SceneError(f"{where}: {p}: row {rows[high]}: column {spec.position_column!r} value {travel[high]:g} m "
                         f"moves the slide's front beyond the end of the profile (allowed {spec.position_column} <= "
                         f"{ranges.start_s_max_m - slide.start_s_m:g} m: the profile's arc length "
                         f"{ranges.path_length_m:g} m less the slide's length {ranges.slide_length_m:g} m and "
                         f"slide.start_s_m = {slide.start_s_m:g} m)")
