"""How fine a scene can be on this machine: the particle count and memory of a run, estimated from the
scene's geometry before anything is built, against the memory the machine has available.

The estimate (:func:`estimate`) counts

* fluid particles: the water area over the area per particle (dx^2; staggered lattice dx^2 / 2); a valley's
  water is the area under its still-water level above the filleted ground, a tank's the sum of its blocks;
* wall particles: a valley's ground is ``layers`` rows (enough for the kernel support 2h) under the whole
  profile; a tank's walls are ``layers`` rows along both sides and the bottom, with filled corners;
* slide particles: the slide's area over dx^2 plus its base row;

and prices them at the bytes per particle measured as the peak resident memory (RSS) of whole runs (the
solver's arrays, the particle builder's temporaries and the Python-side outputs), plus the animation frames
a valley run keeps until the end (13 bytes per moving particle per frame, twice while frames.npz is written)
and the memory of the process before it builds anything (Python, numpy, numba's compiled code).

The prices are the peak resident memory of whole runs at several spacings, with the solver rows added since
(the solver arrays alone: :func:`solver_bytes_per_particle`; the Verlet lists: :func:`list_bytes_per_particle`,
added at the scene's h/dx); the measurements behind them are in docs/accuracy.md (How the memory estimate is
priced).
"""
from __future__ import annotations

import math
import os

# peak-RSS bytes per particle of whole runs (see the module docstring), rounded up
TANK_BYTES_PER_PARTICLE = 680.0  # 534 measured + 144 of rows added since, rounded up; without the lists
VALLEY_BYTES_PER_PARTICLE = 850.0  # 703 + 144, rounded up
# an animation frame stores x, z (float32), speed (float16), kind (int8), body (int16) of each moving particle;
# frames.npz concatenates them, so they are held twice while it is written
FRAME_BYTES_PER_PARTICLE = 2.0 * 13.0
# the process before it builds particles (measured 205-240 MB), plus the solver's first compilation when the
# on-disk cache is cold (a fresh install): a 130,000-particle tank run peaked at 274 MB warm, 393 MB with an
# empty cache, and 506 MB in the test suite of a fresh clone (+120 to +232 MB)
COMPILE_BYTES = 300.0e6
BASE_BYTES = 260.0e6 + COMPILE_BYTES
# a run may use this fraction of the memory available when it is loaded (the rest: plots, the report,
# the operating system and whatever else starts meanwhile)
USABLE_FRACTION = 0.8


def solver_bytes_per_particle() -> int:
    """Bytes per particle of the compiled solver's own arrays (landsurge.sph.solver.WaterSolver)."""
    from landsurge.sph import layout as L

    return 8 * (L.N_FIELDS + L.N_RATES + L.N_SORTED_FIELDS_GRADIENTS + L.N_PACK) + 8 * 7  # + kind, body, pid, 2 scratch, work, flags


def list_bytes_per_particle(h_over_dx: float, particles_per_dx2: float = 1.0) -> float:
    """Bytes per particle of the Verlet lists (int32 rows of the width ``WaterSolver.initial_list_width`` gives,
    and two int32 counts); ``particles_per_dx2``: 1 on a square lattice, 2 on the staggered one."""
    from landsurge.sph.scheme import SKIN_OVER_H

    width = int(1.3 * math.pi * ((2.0 + SKIN_OVER_H) * h_over_dx) ** 2 * particles_per_dx2) + 16
    return 4.0 * width + 8.0


def available_memory_bytes() -> float | None:
    """Memory available to a new process: MemAvailable of /proc/meminfo (Linux), else the free physical pages
    (os.sysconf); None when neither is known."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES")) * float(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _wall_layers(scene, dx) -> tuple[int, float]:
    """Wall particle rows and the lattice's row spacing s, as the particle builders choose them."""
    solver = scene.solver
    s = 0.5 * dx if solver.lattice == "staggered" else dx
    h = solver.kernel.h_over_dx * dx
    if solver.walls.name == "lennard_jones":
        return 2, s
    return solver.walls.layers or int(math.ceil(2.0 * h / s - 1e-9)), s


def _area_per_particle(scene, dx) -> float:
    return 0.5 * dx * dx if scene.solver.lattice == "staggered" else dx * dx


def geometry_terms(scene, path=None) -> dict:
    """Spacing-independent lengths and areas of a scene: particles(dx) = areas / a(dx) + lengths * rows / s."""
    if scene.valley is None:
        tank = scene.tank
        area = sum((b.x_max_m - b.x_min_m) * (b.y_max_m - b.y_min_m) for b in scene.water.blocks)
        return {"kind": "tank", "water_area_m2": area, "wall_length_m": 2.0 * tank.height_m + tank.length_m,
                "corners": 2, "slide_area_m2": 0.0, "slide_length_m": 0.0}
    from landsurge.landslide.path import GroundPath

    valley = scene.valley
    # the modelled profile (shorter than profile_m where the valley ends in an absorbing zone)
    profile = getattr(valley, "model_profile_m", valley.profile_m)
    if path is None or list(profile) != list(valley.profile_m):
        path = GroundPath(profile, valley.corner_radius_m)
    level = valley.water_level_m
    _, x, z, _, _ = path.sample(max(path.length_m / 4000.0, 1e-6))
    depth = [max(level - zi, 0.0) for zi in z]
    area = sum((x[i + 1] - x[i]) * 0.5 * (depth[i] + depth[i + 1]) for i in range(len(x) - 1))
    slide_area = slide_length = 0.0
    if scene.slide is not None:
        from landsurge.scenes.slide import slide_shape

        shape = slide_shape(scene.slide)
        slide_area, slide_length = shape.area_m2, shape.length_m
    return {"kind": "valley", "water_area_m2": float(area), "wall_length_m": float(path.length_m), "corners": 0,
            "slide_area_m2": float(slide_area), "slide_length_m": float(slide_length)}


def estimate(scene, dx=None, path=None, terms=None) -> dict:
    """Particles and peak memory (bytes) of a run of ``scene`` at spacing ``dx`` (default: the scene's)."""
    dx = float(dx if dx is not None else scene.resolution.dx_m)
    terms = terms or geometry_terms(scene, path)
    layers, s = _wall_layers(scene, dx)
    a = _area_per_particle(scene, dx)
    fluid = terms["water_area_m2"] / a
    walls = terms["wall_length_m"] * layers / s + terms["corners"] * layers * layers
    slide = terms["slide_area_m2"] / a + terms["slide_length_m"] / s if terms["slide_area_m2"] > 0.0 else 0.0
    n = fluid + walls + slide
    if terms["kind"] == "valley":
        frames = scene.output.animation_frames
        per = VALLEY_BYTES_PER_PARTICLE
        frame_bytes = frames * FRAME_BYTES_PER_PARTICLE * (fluid + slide)
    else:
        per, frame_bytes = TANK_BYTES_PER_PARTICLE, 0.0
    per += list_bytes_per_particle(scene.solver.kernel.h_over_dx, dx * dx / a)
    return {"dx_m": dx, "fluid": fluid, "walls": walls, "slide": slide, "particles": n,
            "bytes": BASE_BYTES + per * n + frame_bytes}


def finest_dx(scene, budget_bytes: float, path=None, terms=None) -> float:
    """The smallest spacing whose estimated peak memory fits in ``budget_bytes``, rounded up to 3 significant
    digits (so that it fits); the estimate falls as dx grows, so a bisection on log(dx) finds it."""
    terms = terms or geometry_terms(scene, path)
    if estimate(scene, 100.0, terms=terms)["bytes"] > budget_bytes:
        return math.inf
    lo, hi = 1e-9, 100.0  # lo does not fit, hi fits
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if estimate(scene, mid, terms=terms)["bytes"] <= budget_bytes:
            hi = mid
        else:
            lo = mid
        if hi / lo < 1.0 + 1e-9:
            break
    step = 10.0 ** (math.floor(math.log10(hi)) - 2)
    return float(f"{math.ceil(hi / step - 1e-6) * step:.3g}")


def check_memory(scene, source: str, path=None, available=None) -> None:
    """Refuse (SceneError naming resolution.dx_m) a scene whose run would not fit in this machine's memory."""
    from landsurge.scenes.schema import SceneError

    available = available_memory_bytes() if available is None else available
    if available is None:
        return
    terms = geometry_terms(scene, path)
    est = estimate(scene, terms=terms)
    budget = USABLE_FRACTION * available
    if est["bytes"] <= budget:
        return
    allowed = finest_dx(scene, budget, terms=terms)
    raise SceneError(
        f"{source}: field resolution.dx_m: {scene.resolution.dx_m:g} m needs about {est['particles']:,.0f} particles, "
        f"{est['bytes'] / 1e9:.1f} GB; this machine has {available / 1e9:.1f} GB available (a run may use "
        f"{USABLE_FRACTION:.0%} of it); allowed dx_m >= {allowed:.3g} m")
