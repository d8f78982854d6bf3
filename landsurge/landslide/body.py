"""Slide bodies on a ground path: their shape, where each material point is at path position s, and the
geometry-dependent loads the equation of motion needs.  Knows nothing of particles or of the water solver.

Material coordinates (xi, eta): xi along the base from the slide's rear (0) to its front (L), eta away
from the base.  The shape is a polygon in these coordinates whose base is the segment eta = 0.

* ``rigid``: one block.  Its base is parallel to the chord from the path point at s (rear) to the one at
  s + L (front), so its orientation is the mean slope under the base and turns smoothly over a fillet;
  over a concave bend it rests on the ground under its middle (lowered by the chord's sagitta).
* ``soil``: a chain of slices that each follow the path at their own position s + xi, normal to the
  local ground.  All slices move with the same path speed (one degree of freedom), so they keep
  contact without gaps or overlap; over a bend of curvature kappa a material layer at height eta sits
  at eta' with eta = eta' - kappa eta'^2 / 2, which keeps every material element's area (the area
  element of normal-offset coordinates is (1 - kappa eta') d xi d eta'), so the mass is conserved
  while the slide stretches and bends to the ground.

s is the arc length of the slide's rear along the path; the slide's distance travelled is s - s0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from landsurge.landslide.dynamics import SlideLoads
from landsurge.landslide.path import GroundPath


def polygon_area(xs, zs) -> float:
    """Signed area (shoelace formula; > 0 counter-clockwise)."""
    return 0.5 * float(np.dot(xs, np.roll(zs, -1)) - np.dot(zs, np.roll(xs, -1)))


def polygon_centroid(xs, zs):
    cross = xs * np.roll(zs, -1) - np.roll(xs, -1) * zs
    a = 0.5 * cross.sum()
    if abs(a) < 1e-300:
        return float(np.mean(xs)), float(np.mean(zs)), 0.0
    cx = ((xs + np.roll(xs, -1)) * cross).sum() / (6.0 * a)
    cz = ((zs + np.roll(zs, -1)) * cross).sum() / (6.0 * a)
    return float(cx), float(cz), float(a)


def clip_below(xs, zs, level):
    """The part of a polygon below z = level (Sutherland-Hodgman against one half-plane)."""
    out_x, out_z = [], []
    n = len(xs)
    for i in range(n):
        x1, z1 = xs[i], zs[i]
        x2, z2 = xs[(i + 1) % n], zs[(i + 1) % n]
        in1, in2 = z1 <= level, z2 <= level
        if in1:
            out_x.append(x1)
            out_z.append(z1)
        if in1 != in2:
            t = (level - z1) / (z2 - z1)
            out_x.append(x1 + t * (x2 - x1))
            out_z.append(level)
    return np.asarray(out_x), np.asarray(out_z)


@njit(cache=True, inline="always")
def _path_piece(s, start_s, length_m):
    """Piece index k and offset u of arc length s on the path (GroundPath._locate: s clamped to the path)."""
    sc = min(max(s, 0.0), length_m)
    k = start_s.size - 1
    while k > 0 and start_s[k] > sc:
        k -= 1
    return k, sc - start_s[k]


@njit(cache=True, inline="always")
def _soil_point(xi, eta, s, start_s, x0, z0, phi0, cos0, sin0, curv, length_m, window):
    """World (x, z) of one soil-slide material point (xi, eta) with the rear at path position s (see
    :func:`soil_points`); cos0, sin0: cos and sin of each piece's start angle phi0."""
    sp = s + xi
    k, u = _path_piece(sp, start_s, length_m)
    kap = curv[k]
    phi = phi0[k] + kap * u
    sin_phi = math.sin(phi)
    cos_phi = math.cos(phi)
    if kap == 0.0:
        bx = x0[k] + u * cos0[k]
        bz = z0[k] + u * sin0[k]
    else:
        bx = x0[k] + (sin_phi - sin0[k]) / kap
        bz = z0[k] + (cos0[k] - cos_phi) / kap
    kp, up = _path_piece(sp + 0.5 * window, start_s, length_m)
    km, um = _path_piece(sp - 0.5 * window, start_s, length_m)
    kappa = ((phi0[kp] + curv[kp] * up) - (phi0[km] + curv[km] * um)) / window
    root = math.sqrt(max(1.0 - 2.0 * kappa * eta, 0.0))
    eta_world = 2.0 * eta / (1.0 + root)
    return bx + eta_world * -sin_phi, bz + eta_world * cos_phi


@njit(cache=True)
def _start_angles(phi0):
    """cos and sin of each path piece's start angle (math's, as the per-point formula calls them)."""
    cos0 = np.empty(phi0.size)
    sin0 = np.empty(phi0.size)
    for k in range(phi0.size):
        cos0[k] = math.cos(phi0[k])
        sin0[k] = math.sin(phi0[k])
    return cos0, sin0


@njit(cache=True)
def soil_points(xi, eta, s, start_s, x0, z0, phi0, curv, length_m, window, out_x, out_z):
    """World (x, z) of soil-slide material points (xi[i], eta[i]) with the rear at path position s[i] (flat
    arrays of one length; SlideBody.place for kind 'soil', the same arithmetic per point as its numpy form).

    The base point is the path at s + xi: a straight piece is x0 + u (cos phi0, sin phi0), an arc of
    curvature kappa x0 + ((sin(phi0 + kappa u) - sin phi0) / kappa, (cos phi0 - cos(phi0 + kappa u)) / kappa).
    The point lies along the ground normal n = (-sin phi, cos phi), phi = phi0 + kappa u, at the height
    eta' that keeps the material area, eta = eta' - kappa eta'^2 / 2, i.e. eta' = 2 eta / (1 + sqrt(1 - 2
    kappa eta)) (the area element of normal-offset coordinates is (1 - kappa eta') d xi d eta'), with kappa
    the curvature averaged over the window (the slide's thickness): (phi(s + w/2) - phi(s - w/2)) / w.
    sin(phi0 + kappa u) is sin phi, so each point costs two sines and cosines."""
    cos0, sin0 = _start_angles(phi0)
    for i in range(xi.size):
        out_x[i], out_z[i] = _soil_point(xi[i], eta[i], s[i], start_s, x0, z0, phi0, cos0, sin0, curv, length_m,
                                         window)


@njit(cache=True)
def soil_velocity_factors(xi, eta, s, ds, start_s, x0, z0, phi0, curv, length_m, window, out):
    """X, dX/ds and d2X/ds2 of soil-slide material points by central differences over s - ds, s, s + ds
    (:meth:`SlideBody.velocity_factors`, the same arithmetic as its numpy form): rows of ``out`` are x, z,
    dx/ds, dz/ds, d2x/ds2, d2z/ds2."""
    cos0, sin0 = _start_angles(phi0)
    two_ds = 2 * ds
    ds2 = ds * ds
    for i in range(xi.size):
        xm, zm = _soil_point(xi[i], eta[i], s - ds, start_s, x0, z0, phi0, cos0, sin0, curv, length_m, window)
        xc, zc = _soil_point(xi[i], eta[i], s, start_s, x0, z0, phi0, cos0, sin0, curv, length_m, window)
        xp, zp = _soil_point(xi[i], eta[i], s + ds, start_s, x0, z0, phi0, cos0, sin0, curv, length_m, window)
        out[0, i] = xc
        out[1, i] = zc
        out[2, i] = (xp - xm) / two_ds
        out[3, i] = (zp - zm) / two_ds
        out[4, i] = (xp - 2 * xc + xm) / ds2
        out[5, i] = (zp - 2 * zc + zm) / ds2


@njit(cache=True)
def path_normals(s, xi, start_s, phi0, curv, length_m, nx, nz):
    """Unit ground normal (-sin phi, cos phi) of the path at s + xi[k], phi = phi0 + kappa u on its piece
    (GroundPath.normal, the same arithmetic per point)."""
    for k in range(xi.size):
        kk, u = _path_piece(s + xi[k], start_s, length_m)
        phi = phi0[kk] + curv[kk] * u
        nx[k] = -math.sin(phi)
        nz[k] = math.cos(phi)


@dataclass(frozen=True)
class SlideShape:
    """Cross-section in material coordinates: a counter-clockwise polygon with its base on eta = 0."""

    xi: np.ndarray
    eta: np.ndarray
    name: str = "polygon"

    @classmethod
    def rectangle(cls, length_m, thickness_m):
        return cls(np.array([0.0, length_m, length_m, 0.0]), np.array([0.0, 0.0, thickness_m, thickness_m]), "rectangle")

    @classmethod
    def wedge(cls, length_m, thickness_m, apex_fraction=0.5):
        """Triangle on a base of ``length_m`` with its apex ``thickness_m`` above the base at apex_fraction * L."""
        return cls(np.array([0.0, length_m, apex_fraction * length_m]), np.array([0.0, 0.0, thickness_m]), "wedge")

    @classmethod
    def polygon(cls, vertices):
        v = np.asarray(vertices, dtype=float)
        xi, eta = v[:, 0], v[:, 1]
        if polygon_area(xi, eta) < 0.0:
            xi, eta = xi[::-1], eta[::-1]
        return cls(xi.copy(), eta.copy(), "polygon")

    @property
    def length_m(self) -> float:
        return float(self.xi.max() - self.xi.min())

    @property
    def area_m2(self) -> float:
        return abs(polygon_area(self.xi, self.eta))

    @property
    def thickness_m(self) -> float:
        return float(self.eta.max())

    def thickness_at(self, xi):
        """Height of the polygon above the base at each xi (its top boundary; 0 outside [0, L])."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        top = np.zeros_like(xi)
        n = self.xi.size
        for i in range(n):
            x1, e1 = self.xi[i], self.eta[i]
            x2, e2 = self.xi[(i + 1) % n], self.eta[(i + 1) % n]
            if x1 == x2:
                continue
            lo, hi = min(x1, x2), max(x1, x2)
            inside = (xi >= lo) & (xi <= hi)
            e = e1 + (xi - x1) * (e2 - e1) / (x2 - x1)
            top = np.where(inside, np.maximum(top, e), top)
        return top


class SlideBody:
    """A slide of density rho_s on a ground path; ``kind`` is 'rigid' or 'soil'."""

    def __init__(self, shape: SlideShape, path: GroundPath, *, kind: str, density_kgm3: float,
                 water_level_m: float, water_density_kgm3: float, gravity_mps2: float, n_slices: int = 40):
        if kind not in ("rigid", "soil"):
            raise ValueError(f"slide kind {kind!r}: allowed rigid, soil")
        self.shape = shape
        self.path = path
        self.kind = kind
        self.density_kgm3 = float(density_kgm3)
        self.water_level_m = float(water_level_m)
        self.water_density_kgm3 = float(water_density_kgm3)
        self.gravity_mps2 = float(gravity_mps2)
        self.length_m = shape.length_m
        self.mass_kg = self.density_kgm3 * shape.area_m2
        self._frames = {}
        self._curvature_window = max(shape.thickness_m, 1e-9)  # smoothed_curvature's window
        self._outline_points = {}
        # slices: material strips of equal width with the shape's mean thickness over each strip
        n = max(int(n_slices), 1) if kind == "soil" else 1
        edges = np.linspace(0.0, self.length_m, n + 1)
        self.slice_edges = edges
        fine = np.linspace(0.0, self.length_m, 40 * n + 1)
        t_fine = shape.thickness_at(fine)
        self.slice_thickness = np.array([np.mean(t_fine[40 * k:40 * k + 41]) for k in range(n)])
        self.slice_mass = self.density_kgm3 * self.slice_thickness * np.diff(edges)
        # the rigid slide is one element with the polygon's own area
        if kind == "rigid":
            self.slice_mass = np.array([self.mass_kg])

    # ------------------------------------------------------------------ placement
    def frame(self, s):
        """Rigid body frame at s: rear base point, unit chord tangent, unit normal (away from the ground)."""
        key = float(s)
        cache = self._frames
        if key in cache:
            return cache[key]
        if len(cache) > 16:
            cache.clear()
        cache[key] = value = self._frame(key)
        return value

    def _frame(self, s):
        xr, zr = self.path.point(s)
        xf, zf = self.path.point(s + self.length_m)
        dx, dz = xf - xr, zf - zr
        norm = math.hypot(dx, dz)
        if norm < 1e-12:
            phi = float(self.path.tangent_angle(s))
            tx, tz = math.cos(phi), math.sin(phi)
        else:
            tx, tz = dx / norm, dz / norm
        nx, nz = -tz, tx
        # over a concave bend the chord leaves a gap above the ground under its middle (the sagitta,
        # L^2 / 8R); the block is lowered onto the ground there, its ends sinking as deep into the ground,
        # so no water is trapped under the base and squeezed when the gap closes
        xm, zm = self.path.point(s + self.length_m * np.linspace(0.05, 0.95, 37))
        gap = float(np.max((xr - xm) * nx + (zr - zm) * nz))
        if gap > 0.0:
            xr, zr = xr - gap * nx, zr - gap * nz
        return float(xr), float(zr), tx, tz, nx, nz

    def place(self, xi, eta, s):
        """World (x, z) of material points (xi, eta) when the slide's rear is at path position s."""
        xi = np.asarray(xi, dtype=float)
        eta = np.asarray(eta, dtype=float)
        if self.kind == "rigid":
            xr, zr, tx, tz, nx, nz = self.frame(s)
            return xr + xi * tx + eta * nx, zr + xi * tz + eta * nz
        path = self.path
        if np.ndim(s) == 0 and xi.ndim == 1 and eta.shape == xi.shape:  # one position: no broadcasting
            out_x = np.empty(xi.size)
            out_z = np.empty(xi.size)
            soil_points(np.ascontiguousarray(xi), np.ascontiguousarray(eta), np.full(xi.size, float(s)),
                        path.piece_start_s, path.piece_x0, path.piece_z0, path.piece_phi0, path.piece_curvature,
                        path.length_m, self._curvature_window, out_x, out_z)
            return out_x, out_z
        xi_b, eta_b, s_b = np.broadcast_arrays(xi, eta, np.asarray(s, dtype=float))
        shape = xi_b.shape
        xi_f, eta_f, s_f = (np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (xi_b, eta_b, s_b))
        out_x = np.empty(xi_f.size)
        out_z = np.empty(xi_f.size)
        soil_points(xi_f, eta_f, s_f, path.piece_start_s, path.piece_x0, path.piece_z0, path.piece_phi0,
                    path.piece_curvature, path.length_m, self._curvature_window, out_x, out_z)
        if not shape:
            return out_x[0], out_z[0]
        return out_x.reshape(shape), out_z.reshape(shape)

    def smoothed_curvature(self, sp):
        """Curvature averaged over a window of the slide's thickness, (phi(s + w/2) - phi(s - w/2)) / w: a soil
        mass does not follow the ground's curvature on scales below its thickness, and the window average is
        continuous where the fillets start and end (the exact curvature jumps there, and with it the
        thickening of the layers, which would move material points by kappa eta^2 / 2 in one step)."""
        w = self._curvature_window
        return (self.path.tangent_angle(sp + 0.5 * w) - self.path.tangent_angle(sp - 0.5 * w)) / w

    def velocity_factors(self, xi, eta, s, ds=None):
        """X, dX/ds and d2X/ds2 of material points (central differences), so that a point's velocity is
        (dX/ds) v and its acceleration (dX/ds) a + (d2X/ds2) v^2."""
        ds = ds or 1e-4 * max(self.length_m, 1e-3)
        if self.kind == "rigid":
            xm, zm = self.place(xi, eta, s - ds)
            x0, z0 = self.place(xi, eta, s)
            xp, zp = self.place(xi, eta, s + ds)
            return (x0, z0, (xp - xm) / (2 * ds), (zp - zm) / (2 * ds),
                    (xp - 2 * x0 + xm) / (ds * ds), (zp - 2 * z0 + zm) / (ds * ds))
        # the three positions and their differences in one compiled call (the same arithmetic per point)
        xi = np.ascontiguousarray(xi, dtype=np.float64)
        out = np.empty((6, xi.size))
        self.velocity_factors_into(xi.ravel(), np.ascontiguousarray(eta, dtype=np.float64).ravel(), s, out, ds)
        return tuple(row.reshape(xi.shape) for row in out)

    def velocity_factors_into(self, xi, eta, s, out, ds=None):
        """:meth:`velocity_factors` of flat float64 arrays xi, eta into the rows of ``out`` (6 x n): x, z,
        dx/ds, dz/ds, d2x/ds2, d2z/ds2 (a run's per-step call, without new arrays for the soil slide)."""
        ds = ds or 1e-4 * max(self.length_m, 1e-3)
        if self.kind == "rigid":
            for row, values in zip(out, self.velocity_factors(xi, eta, s, ds)):
                row[:] = values
            return out
        path = self.path
        soil_velocity_factors(xi, eta, float(s), float(ds), path.piece_start_s, path.piece_x0, path.piece_z0,
                              path.piece_phi0, path.piece_curvature, path.length_m, self._curvature_window, out)
        return out

    def base_normals_into(self, xi, s, nx, nz):
        """Unit ground normal under material points xi at s into nx, nz: the rigid block's base normal, or for
        the soil slide the path's normal at s + xi."""
        if self.kind == "rigid":
            _, _, _, _, bx, bz = self.frame(s)
            nx[:] = bx
            nz[:] = bz
            return
        path = self.path
        path_normals(float(s), xi, path.piece_start_s, path.piece_phi0, path.piece_curvature, path.length_m, nx, nz)

    def outline(self, s, samples_per_edge: int = 8):
        """World polygon of the slide at s (counter-clockwise), edges subdivided for the soil slide."""
        xi, eta = self.shape.xi, self.shape.eta
        if self.kind == "soil":
            key = int(samples_per_edge)
            if key not in self._outline_points:  # the material points of the subdivided edges, once per count
                n = xi.size
                t = np.linspace(0.0, 1.0, key, endpoint=False)
                self._outline_points[key] = (
                    np.concatenate([xi[i] + t * (xi[(i + 1) % n] - xi[i]) for i in range(n)]),
                    np.concatenate([eta[i] + t * (eta[(i + 1) % n] - eta[i]) for i in range(n)]))
            xi, eta = self._outline_points[key]
        return self.place(xi, eta, s)

    def front_point(self, s):
        return self.place(self.length_m, 0.0, s)

    def centroid(self, s):
        x, z = self.outline(s, 16)
        cx, cz, _ = polygon_centroid(np.asarray(x), np.asarray(z))
        return cx, cz

    # ------------------------------------------------------------------ loads for the equation of motion
    def _slice_arrays(self, s):
        """World coordinates of all slice polygons at once, shape (n_slices, 10): base and top of each strip
        with 3 points between the corners, so a strip over a bend keeps its area to O(kappa^2 dxi^2 / 16)."""
        e = self.slice_edges
        u = np.linspace(0.0, 1.0, 5)
        along = e[:-1, None] + u[None, :] * np.diff(e)[:, None]
        xi = np.concatenate([along, along[:, ::-1]], axis=1)
        eta = np.concatenate([np.zeros_like(along), np.repeat(self.slice_thickness[:, None], 5, axis=1)], axis=1)
        x, z = self.place(xi.ravel(), eta.ravel(), s)
        return np.asarray(x).reshape(xi.shape), np.asarray(z).reshape(xi.shape)

    def _slice_polygons(self, s):
        """World polygons of the slices (the rigid slide: its whole outline)."""
        if self.kind == "rigid":
            x, z = self.outline(s)
            return [(np.asarray(x), np.asarray(z))]
        x, z = self._slice_arrays(s)
        return list(zip(x, z))

    def slice_angles(self, s):
        """Downslope angle under each slice and its curvature (rigid: chord angle and its rate of turn)."""
        if self.kind == "rigid":
            ds = 1e-4 * max(self.length_m, 1e-3)
            phi = [math.atan2(*self.frame(q)[2:4][::-1]) for q in (s - ds, s, s + ds)]
            return np.array([-phi[1]]), np.array([(phi[2] - phi[0]) / (2 * ds)])
        centres = s + 0.5 * (self.slice_edges[:-1] + self.slice_edges[1:])
        return self.path.downslope_angle(centres), self.smoothed_curvature(centres)

    def mass_centre_height(self, s) -> float:
        """Height of the centre of mass (rigid: polygon centroid; soil: mass-weighted slice centroids)."""
        if self.kind == "rigid":
            return self.centroid(s)[1]
        x, z = self._slice_arrays(s)
        xn, zn = np.roll(x, -1, axis=1), np.roll(z, -1, axis=1)
        cross = x * zn - xn * z
        area = 0.5 * cross.sum(axis=1)
        cz = ((z + zn) * cross).sum(axis=1) / (6.0 * area)
        return float(np.sum(self.slice_mass * cz) / self.slice_mass.sum())

    def loads(self, s) -> SlideLoads:
        """Gravity, buoyancy, curvature and drag-area terms at path position s (per metre width).

        Gravity along the path is the generalised force -M g dz_G/ds (z_G: centre of mass), so its work is
        exactly the loss of potential energy; on a straight slope it is M g sin(theta).  Buoyancy is the
        displaced water weight below the still-water level, rho_w g V_k per slice, resolved along and
        normal to the slice's ground; the frontal height S is the submerged extent normal to the base.  The
        area of the placed polygons is returned beside V_sub: over a bend it differs from the nominal area by
        the mapping's O(kappa^2) error, so the submerged fraction is V_sub over it (at most 1), not over the
        nominal area.
        """
        g = self.gravity_mps2
        rho_w = self.water_density_kgm3
        level = self.water_level_m
        ds = 1e-4 * max(self.length_m, 1e-3)
        lo, hi = max(s - ds, 0.0), min(s + ds, self.path.length_m - self.length_m)  # one-sided at the ends
        dzds = (self.mass_centre_height(hi) - self.mass_centre_height(lo)) / (hi - lo) if hi > lo else 0.0
        theta, kappa = self.slice_angles(s)
        masses = self.slice_mass
        sub_areas = np.zeros(masses.size)
        frontal = 0.0
        polygons = self._slice_polygons(s)
        for k, (x, z) in enumerate(polygons):
            if z.min() >= level:
                continue
            cx, cz = (x, z) if z.max() <= level else clip_below(x, z, level)
            if cx.size < 3:
                continue
            sub_areas[k] = abs(polygon_area(cx, cz))
            nx, nz = -math.sin(-theta[k]), math.cos(-theta[k])
            heights = cx * nx + cz * nz
            frontal = max(frontal, float(heights.max() - heights.min()))
        # hydrostatic uplift of the water under the wetted base (used by the coupled mode)
        xi = np.linspace(0.0, self.length_m, 41)
        bx, bz = self.place(xi, np.zeros_like(xi), s)
        depth = np.maximum(level - np.asarray(bz), 0.0)
        uplift = rho_w * g * float(np.sum(0.5 * (depth[1:] + depth[:-1]) * np.diff(xi)))
        return SlideLoads(
            mass_kg=self.mass_kg,
            gravity_along_N=-self.mass_kg * g * dzds,
            gravity_normal_N=float(np.sum(masses * g * np.cos(theta))),
            mass_curvature_kg_per_m=float(np.sum(masses * kappa)),
            submerged_area_m2=float(sub_areas.sum()),
            buoyancy_along_N=float(np.sum(rho_w * g * sub_areas * np.sin(theta))),
            buoyancy_normal_N=float(np.sum(rho_w * g * sub_areas * np.cos(theta))),
            frontal_height_m=frontal,
            base_uplift_N=uplift,
            area_m2=float(sum(abs(polygon_area(np.asarray(x), np.asarray(z))) for x, z in polygons)),
        )

    def area_at(self, s) -> float:
        """Area of the slide's outline at s (constant for both kinds: mass conservation)."""
        x, z = self.outline(s, 64)
        return abs(polygon_area(np.asarray(x), np.asarray(z)))
