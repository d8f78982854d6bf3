"""The screening of a valley scene: the manual's inputs read from the scene (the slide's impact speed from
Koerner's energy line, its volume, thickness and density, the slope and the water depth where it enters, the far
bank's angle and the distance to it; :func:`scene_inputs` says how each was found) and the screening of them
(:func:`screen_scene`)."""
from __future__ import annotations

import math

from landsurge.landslide.dynamics import energy_line_speed
from landsurge.screening.equations import ScreeningInputs, _finite, screen


# ----------------------------------------------------------------------------- from a valley scene
def _crossings(xs, zs, level):
    """x where the polyline crosses z = level (in order)."""
    out = []
    for (x1, z1), (x2, z2) in zip(zip(xs[:-1], zs[:-1]), zip(xs[1:], zs[1:])):
        if (z1 - level) * (z2 - level) < 0.0 or (z2 == level and z1 != level):
            out.append(x1 + (level - z1) / (z2 - z1) * (x2 - x1))
    return out


def scene_inputs(scene) -> tuple[ScreeningInputs, dict]:
    """Screening inputs derived from a 2D valley scene with a slide, and how they were derived.

    * per metre of width: b = 1 m, V = the slide's cross-section area x 1 m; s = its thickness;
    * h = valley.water_level_m - the lowest profile point;
    * alpha = the ground's downslope angle where the path meets the still-water level on the slide's bank;
    * Vs = Koerner's energy line (Eqs. 3.5, 3.9) for the slide centroid from its start to the still-water
      level, v^2 = v0^2 + 2 g (dz - tan(delta) dx), delta the slide's friction angle (mu = tan delta), v0
      its initial speed, dz and dx the centroid's drop and horizontal travel (the centroid of
      ``body.centroid``).  A slide whose centroid starts at or below the water level gets Vs = v0.  The
      speed when the slide's front first touches the water is reported too (``derivation``);
    * far-bank angle beta = atan(h / horizontal distance) from the last lowest profile point to the far
      waterline (the mean slope of that stretch);
    * distance x = from the impact point (the near-bank waterline) to the far-bank toe (the last lowest
      profile point): where the wave arrives at the slope it runs up.
    A slide starting under water also gets slide_length_m and submergence_m (water depth over its
    centroid) for the submerged-slide amplitude."""
    from landsurge.scenes.slide import make_body, make_path
    from landsurge.scenes.schema import SceneError

    if getattr(scene, "valley", None) is None or getattr(scene, "slide", None) is None:
        raise SceneError(f"scene {getattr(scene, 'name', '?')}: screening needs a valley scene with a slide")
    valley, slide = scene.valley, scene.slide
    g = float(scene.gravity_mps2)
    level = float(valley.water_level_m)
    path = make_path(scene)
    body = make_body(scene, path)
    xs = [float(p[0]) for p in valley.profile_m]
    zs = [float(p[1]) for p in valley.profile_m]
    z_min = min(zs)
    depth = level - z_min

    # the impact point: where the path first descends through the still-water level
    s_grid, px, pz, _, _ = path.sample(max(path.length_m / 20000.0, 1e-3))
    below = [i for i in range(len(s_grid)) if pz[i] <= level]
    i0 = below[0]
    if i0 == 0:
        s_wl, x_wl = 0.0, float(px[0])
    else:
        t = (level - pz[i0 - 1]) / (pz[i0] - pz[i0 - 1])
        s_wl = float(s_grid[i0 - 1] + t * (s_grid[i0] - s_grid[i0 - 1]))
        x_wl = float(px[i0 - 1] + t * (px[i0] - px[i0 - 1]))
    alpha = math.degrees(float(path.downslope_angle(s_wl)))

    # impact speed: the centroid's energy line down to the still-water level
    mu = float(slide.mu)
    v0 = float(slide.initial_speed_mps)
    s0 = float(slide.start_s_m)
    s_end = max(path.length_m - body.length_m, s0)
    cx0, cz0 = body.centroid(s0)

    def centroid_z(s):
        return body.centroid(s)[1]

    def first_s(fn, target):
        """First s >= s0 where fn(s) <= target (scan, then bisection); None if never."""
        if fn(s0) <= target:
            return s0
        n = max(int((s_end - s0) / 0.5), 1)
        prev = s0
        for k in range(1, n + 1):
            s = s0 + (s_end - s0) * k / n
            if fn(s) <= target:
                lo, hi = prev, s
                for _ in range(50):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if fn(mid) <= target else (mid, hi)
                return hi
            prev = s
        return None

    s_imp = first_s(centroid_z, level)
    if s_imp is None:
        raise SceneError(f"scene {scene.name}: the slide's centroid never reaches the water level {level:g} m "
                         f"along the profile; nothing to screen")
    cx1, cz1 = body.centroid(s_imp)
    dz, dx = max(cz0 - cz1, 0.0), abs(cx1 - cx0)
    speed = energy_line_speed(dz, dx, mu, v0, g)
    s_front = first_s(lambda s: float(body.front_point(s)[1]), level)
    speed_front = None
    if s_front is not None:
        fx, fz = body.centroid(s_front)
        speed_front = energy_line_speed(max(cz0 - fz, 0.0), abs(fx - cx0), mu, v0, g)

    # far bank: from the last lowest profile point up to the water level
    k_low = max(i for i, z in enumerate(zs) if z == z_min)
    far = _crossings(xs[k_low:], zs[k_low:], level)
    beta = x_toe = None
    if far:
        x_toe = xs[k_low]
        run = far[0] - x_toe
        beta = 90.0 if run <= 0.0 else math.degrees(math.atan2(depth, run))
    distance = None if x_toe is None else x_toe - x_wl
    if distance is not None and distance <= 0.0:
        distance = None

    outline_x, outline_z = body.outline(s0, 16)
    submerged = float(max(outline_z)) <= level
    inputs = ScreeningInputs(
        slide_speed_mps=speed, slide_volume_m3=float(body.shape.area_m2) * 1.0,
        slide_thickness_m=float(body.shape.thickness_m), slide_width_m=1.0,
        slide_density_kgm3=float(slide.density_kgm3), slope_angle_deg=alpha, water_depth_m=depth,
        distance_m=distance, angle_deg=0.0, water_density_kgm3=float(scene.water.density_kgm3),
        gravity_mps2=g, far_bank_angle_deg=beta,
        slide_length_m=float(body.shape.length_m) if submerged else None,
        submergence_m=(level - cz0) if submerged and level - cz0 > 0.0 else None,
    )
    notes = []
    if submerged:
        notes.append("the slide starts under water: the subaerial (impulse product) relations see only its initial "
                     "speed; the submerged slide amplitude (Watts et al.) is given beside them")
    elif cz0 <= level:
        notes.append("the slide's centroid starts at or below the water level: impact speed = initial speed")
    if speed <= 0.0:
        notes.append("zero impact speed: the impulse product relations give no wave")
    if distance is not None and x_toe is not None:
        notes.append("the far-bank toe is the run-up site; x < x_M or x/h < 2.7 there is flagged in validity")
    info = {
        "scene": scene.name,
        "notes": notes,
        "impact_speed_mps": speed,
        "distance_basis": ("horizontal distance from the impact point (near-bank waterline, x = "
                           f"{x_wl:.2f} m) to the far-bank toe (last lowest profile point, x = {x_toe:.2f} m)"
                           if distance is not None else "no far bank below the water level: no distance"),
        "derivation": {
            "width_basis": "per metre of width: slide width b = 1 m, slide volume = its cross-section area x 1 m",
            "water_depth_basis": "the still-water level (valley.water_level_m) minus the lowest profile point",
            "slope_angle_basis": f"ground downslope angle where the path meets the water level (s = {s_wl:.2f} m)",
            "impact_speed_basis": ("Koerner energy line of the slide centroid from its start to the still-water "
                                   "level: v^2 = v0^2 + 2 g (dz - tan(delta) dx)"),
            "impact_speed_korner_mps": speed,
            "friction_coefficient": mu, "friction_angle_deg": math.degrees(math.atan(mu)),
            "initial_speed_mps": v0, "centroid_drop_m": dz, "centroid_run_m": dx,
            "centroid_start_m": [cx0, cz0], "centroid_at_impact_m": [cx1, cz1], "s_at_impact_m": s_imp,
            "impact_speed_front_entry_mps": speed_front,
            "impact_point_x_m": x_wl, "far_bank_toe_x_m": x_toe,
            "far_bank_waterline_x_m": far[0] if far else None,
            "far_bank_angle_basis": "atan(h / horizontal run) from the last lowest profile point to the far waterline",
            "slide_starts_submerged": submerged,
        },
    }
    return inputs, info


def screen_scene(scene) -> dict:
    """:func:`screen` of the inputs :func:`scene_inputs` derives from a valley scene with a slide, plus
    "impact_speed_mps", "distance_basis" and "derivation"."""
    inputs, info = scene_inputs(scene)
    out = screen(inputs)
    out.update(_finite(info))
    return out
