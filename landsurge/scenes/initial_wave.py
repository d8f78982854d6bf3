"""A solitary wave in the water at t = 0: its surface, its velocity field and the checks of where it may stand.

Surface (Synolakis 1987, the initial wave of his run-up experiments and of the NTHMP benchmark built on them):
eta(x) = H sech^2(gamma (x - x_s) / d), gamma = sqrt(3 H / (4 d)), d the still-water depth under the crest.
Depth-averaged velocity, two forms: 'mass_flux', u = c eta / (d + eta) with Rayleigh's celerity
c = sqrt(g (d + H)), so that the water column carries the mass flux c eta of a wave of permanent form (better
balanced for large H / d); 'long_wave', u = eta sqrt(g / d), the benchmark's own.  The vertical velocity follows
from continuity for a depth-uniform u: w = -(z - z_b) du/dx.  Pure functions of arrays: the particle builder
(landsurge.scenes.valley) places the water and its velocities with them.
"""
from __future__ import annotations

import math

import numpy as np

# the wave's extent that must lie over a flat bed: where eta falls to this fraction of H (sech^2 y = 0.05 at
# y = arccosh(sqrt(20))), the NTHMP benchmark's own placement of Synolakis' wave, whose toe-side tail reaches the
# beach's toe at eta = H / 20
EXTENT_FRACTION = 0.05
# the largest solitary wave of permanent form has H / d about 0.78 (Longuet-Higgins & Fenton 1974)
MAX_HEIGHT_OVER_DEPTH = 0.78


def wave_number(height_m: float, depth_m: float) -> float:
    """gamma / d: the sech^2 argument per metre."""
    return math.sqrt(3.0 * height_m / (4.0 * depth_m)) / depth_m


def half_extent_m(height_m: float, depth_m: float, fraction: float = EXTENT_FRACTION) -> float:
    """Distance from the crest to where eta = fraction H."""
    return math.acosh(1.0 / math.sqrt(fraction)) / wave_number(height_m, depth_m)


def surface(x, height_m: float, depth_m: float, crest_x_m: float):
    """eta(x) = H sech^2(gamma (x - x_s) / d)."""
    k = wave_number(height_m, depth_m)
    return height_m / np.cosh(k * (np.asarray(x, dtype=float) - crest_x_m)) ** 2


def velocity(x, z, bed_z, height_m: float, depth_m: float, crest_x_m: float, sign: float, form: str, g: float):
    """(u, w) of the water at (x, z) over a bed at bed_z; ``sign`` +1 travels along +x, -1 along -x."""
    x = np.asarray(x, dtype=float)
    k = wave_number(height_m, depth_m)
    eta = surface(x, height_m, depth_m, crest_x_m)
    deta = -2.0 * k * eta * np.tanh(k * (x - crest_x_m))
    if form == "long_wave":
        factor = math.sqrt(g / depth_m)
        u, du = factor * eta, factor * deta
    else:
        c = math.sqrt(g * (depth_m + height_m))
        u = c * eta / (depth_m + eta)
        du = c * depth_m * deta / (depth_m + eta) ** 2
    w = -(np.asarray(z, dtype=float) - np.asarray(bed_z, dtype=float)) * sign * du
    return sign * u, w


def placement_problem(profile, level_m: float, height_m: float, crest_x_m: float) -> str | None:
    """Why a solitary wave cannot stand at ``crest_x_m`` over this profile (None: it can): the crest over water,
    H / d within the solitary wave's range, and the wave's extent (to eta = EXTENT_FRACTION H) over a bed
    flat to 1 % of d."""
    xs = np.array([p[0] for p in profile], dtype=float)
    zs = np.array([p[1] for p in profile], dtype=float)
    if not xs[0] < crest_x_m < xs[-1]:
        return f"the crest at x = {crest_x_m:g} m lies outside the profile (allowed {xs[0]:g} < crest_x_m < {xs[-1]:g})"
    depth = level_m - float(np.interp(crest_x_m, xs, zs))
    if depth <= 0.0:
        return f"the crest at x = {crest_x_m:g} m is over dry ground (allowed: where the bed lies below the water)"
    if height_m > MAX_HEIGHT_OVER_DEPTH * depth:
        return (f"H = {height_m:g} m is {height_m / depth:.3g} times the depth {depth:g} m under the crest; a "
                f"solitary wave exists up to H/d = {MAX_HEIGHT_OVER_DEPTH} (allowed height_m <= "
                f"{MAX_HEIGHT_OVER_DEPTH * depth:.4g} m)")
    reach = half_extent_m(height_m, depth)
    grid = np.linspace(crest_x_m - reach, crest_x_m + reach, 201)
    bed = np.interp(grid, xs, zs)
    if grid[0] < xs[0] or grid[-1] > xs[-1] or float(np.max(np.abs(bed - (level_m - depth)))) > 0.01 * depth:
        return (f"the wave reaches {reach:.4g} m either side of its crest (to eta = {EXTENT_FRACTION:.0%} of H), from x = {grid[0]:.4g} "
                f"to {grid[-1]:.4g} m, where the bed is not flat (allowed: a crest at least that far from the "
                f"slopes, over the bed's flat part)")
    return None
