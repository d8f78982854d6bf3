"""Empirical impulse-wave screening: the wave a landslide makes, in seconds rather than hours.

The relations are those of the impulse wave manual: Heller, Hager & Minor (2009), *Landslide generated
impulse waves in reservoirs: basics and computation*, VAW-Mitteilungen 211, ETH Zurich, and its second
edition, Evers, Heller, Fuchs, Hager & Boes (2019), VAW-Mitteilungen 254 (doi:10.3929/ethz-b-000413216),
which keeps the 2D relations and replaces the 3D ones.  Equation numbers below are those of the second
edition.  Added: the run-up of Mueller (1995) and of Synolakis (1987), and the characteristic amplitude of
a submerged translational slide (Watts et al. 2003, 2005; Grilli & Watts 2005).

How each relation was checked (the manual itself could not be read here: only the title pages of its
stored copies were available).  Every coefficient was compared with independent public transcriptions,
and where those transcriptions record the manual's worked examples, with the printed numbers:

* P (3.12) and the 2D maxima (3.13)-(3.16): identical in three independent transcriptions; reproduce
  the manual's Example 1 (P = 0.64) and its Lake Askja example (P = 0.49, H_M = 43.3 m, x_M = 531 m).
* 2D decay H(x), a(x) (3.19): two transcriptions agree; the manual writes the decay as x^(-4/15).
  T(x) (3.20): the form 9 [P (x/h)^(5/4)]^(1/4) of one transcription checked cell by cell against the
  manual's spreadsheet; a second transcription has 9 P^(5/16) (x/h)^(1/4) instead.  The first is used.
* Celerity c = [g (h + a)]^(1/2) and wavelength L = T c: two transcriptions agree.
* Koerner's impact speed (3.5), chained over slopes (3.9): reproduces Example 1's 41.3 and 58.0 m/s
  and Example 2's 32.2 m/s.
* 3D (3.22)-(3.31): the impact-zone radii, the three generation amplitudes and their radial and
  angular decay reproduce all eleven numbers the manual prints for Example 2 (204 m, 177 m, 178 m;
  2.8, 5.6, 7.4 m at r = 730 m, gamma = 0; 0.5, 0.9, 2.2 m at r = 1100 m, gamma = 80 deg), and the
  generation amplitudes reproduce Example 1 (14.4, 22.7, 10.1 m).
* Mueller (1995) run-up: NOT verified from a source; the form is the one given in the project brief.
* Synolakis (1987) run-up and non-breaking limit: one public transcription agrees (coefficients 2.831
  and 0.8183, exponents 5/4 and -10/9).
* Watts / Grilli characteristic amplitude: agrees with Geoscience Australia's ANUGA implementation
  (``anuga/tsunami_source/smf.py``, after Watts et al. 2005), which also states its validity ranges.
* The manual's wave-type product / classification could not be verified and is not computed.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional

from landsurge.landslide.dynamics import energy_line_speed  # noqa: F401  (the screening's speed, also its API)

G_DEFAULT = 9.81

MANUAL_1 = ("Heller, V., Hager, W.H., Minor, H.-E. (2009). Landslide generated impulse waves in reservoirs: "
            "basics and computation. VAW-Mitteilungen 211, ETH Zurich.")
MANUAL_2 = ("Evers, F.M., Heller, V., Fuchs, H., Hager, W.H., Boes, R.M. (2019). Landslide-generated impulse "
            "waves in reservoirs: basics and computation, 2nd edition. VAW-Mitteilungen 254, ETH Zurich. "
            "doi:10.3929/ethz-b-000413216")
HELLER_HAGER_2010 = ("Heller, V., Hager, W.H. (2010). Impulse product parameter in landslide generated impulse "
                     "waves. J. Waterway, Port, Coastal, Ocean Eng. 136(3), 145-155.")
EVERS_2019 = ("Evers, F.M., Hager, W.H., Boes, R.M. (2019). Spatial impulse wave generation and propagation. "
              "J. Waterway, Port, Coastal, Ocean Eng. 145(3).")
KOERNER_1976 = "Koerner, H.J. (1976). Reichweite und Geschwindigkeit von Bergstuerzen und Fliessschneelawinen. " \
               "Rock Mechanics 8, 225-256."
MUELLER_1995 = ("Mueller, D.R. (1995). Auflaufen und Ueberschwappen von Impulswellen an Talsperren. "
                "VAW-Mitteilungen 137, ETH Zurich.")
SYNOLAKIS_1987 = "Synolakis, C.E. (1987). The runup of solitary waves. J. Fluid Mech. 185, 523-545."
WATTS_2003 = ("Watts, P., Grilli, S.T., Kirby, J.T., Fryer, G.J., Tappin, D.R. (2003). Landslide tsunami case "
              "studies using a Boussinesq model and a fully nonlinear tsunami generation model. Nat. Hazards "
              "Earth Syst. Sci. 3, 391-402.")
GRILLI_WATTS_2005 = ("Grilli, S.T., Watts, P. (2005). Tsunami generation by submarine mass failure. I: Modeling, "
                     "experimental validation, and sensitivity analyses. J. Waterway, Port, Coastal, Ocean Eng. "
                     "131(6), 283-297; Watts, P., Grilli, S.T., Tappin, D.R., Fryer, G.J. (2005). II: Predictive "
                     "equations and case studies. 131(6), 298-310.")
REFERENCES = [MANUAL_1, MANUAL_2, HELLER_HAGER_2010, EVERS_2019, KOERNER_1976, MUELLER_1995, SYNOLAKIS_1987,
              WATTS_2003, GRILLI_WATTS_2005]

# ----------------------------------------------------------------------------- validity ranges
# 2D (channel) relations, manual Table 3-2 (2nd ed.): the experiments' ranges
RANGES_2D = {
    "F": (0.86, 6.83),          # slide Froude number Vs / (g h)^(1/2)
    "S": (0.09, 1.64),          # relative slide thickness s / h
    "M": (0.11, 10.02),         # relative slide mass rho_s V / (rho_w b h^2)
    "P": (0.17, 8.13),          # impulse product parameter
    "alpha_deg": (30.0, 90.0),  # slide impact angle
    "D": (0.59, 1.72),          # relative (bulk) slide density rho_s / rho_w
    "V": (0.05, 5.94),          # relative slide volume V / (b h^2)
    "B": (0.74, 3.33),          # relative slide width b / h (channel width of the experiments)
    "X": (2.7, 59.2),           # relative distance x / h of the at-distance relations
}
# 3D relations, manual Table 3-3 (2nd ed.; D extended by its Section 3.2.4.3)
RANGES_3D = {
    "F": (0.4, 3.4), "S": (0.15, 0.6), "M": (0.25, 1.0), "V": (0.187, 0.75), "D": (0.59, 1.72),
    "B": (0.83, 5.0), "P": (0.13, 2.08), "alpha_deg": (30.0, 90.0), "r_over_h": (1.0, 16.0),
    "gamma_deg": (-90.0, 90.0),
}
# Watts et al. (2005) translational slide, as stated in ANUGA's smf.py
RANGES_WATTS = {"slope_deg": (5.0, 30.0), "d_over_b": (0.06, 1.5), "T_over_b": (0.008, 0.2),
                "gamma": (1.46, 2.93)}
# the 2D parameters whose ranges decide "inside_validity" (B is reported but not counted: see screen())
INSIDE_VALIDITY_KEYS = ("F", "S", "M", "P", "alpha_deg", "D", "V")


class ScreeningInputError(ValueError):
    """An input outside its allowed range; ``field`` names the ScreeningInputs field."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.detail = message


@dataclass(frozen=True)
class ScreeningInputs:
    """Inputs of :func:`screen`, SI units.  ``angle_deg`` is the 3D propagation angle gamma (0: the slide
    direction); ``distance_m`` is the streamwise distance x (2D) and the radial distance r (3D) from the
    impact; ``slide_length_m`` and ``submergence_m`` (initial water depth over the slide's centre) are for
    the submerged-slide amplitude of Watts et al."""

    slide_speed_mps: float
    slide_volume_m3: float
    slide_thickness_m: float
    slide_width_m: float
    slide_density_kgm3: float
    slope_angle_deg: float
    water_depth_m: float
    distance_m: Optional[float] = None
    angle_deg: float = 0.0
    water_density_kgm3: float = 1000.0
    gravity_mps2: float = G_DEFAULT
    far_bank_angle_deg: Optional[float] = None
    slide_length_m: Optional[float] = None
    submergence_m: Optional[float] = None


# allowed ranges of the inputs: (lower, upper, lower open, upper open)
INPUT_RANGES = {
    "slide_speed_mps": (0.0, 1000.0, False, False),
    "slide_volume_m3": (0.0, math.inf, True, True),
    "slide_thickness_m": (0.0, math.inf, True, True),
    "slide_width_m": (0.0, math.inf, True, True),
    "slide_density_kgm3": (0.0, 30000.0, True, False),
    "slope_angle_deg": (0.0, 90.0, True, False),
    "water_depth_m": (0.0, math.inf, True, True),
    "distance_m": (0.0, math.inf, True, True),
    "angle_deg": (-180.0, 180.0, False, False),
    "water_density_kgm3": (0.0, 30000.0, True, False),
    "gravity_mps2": (0.0, 1000.0, True, False),
    "far_bank_angle_deg": (0.0, 90.0, True, False),
    "slide_length_m": (0.0, math.inf, True, True),
    "submergence_m": (0.0, math.inf, True, True),
}
INPUT_UNITS = {"slide_speed_mps": "m/s", "slide_volume_m3": "m^3", "slide_thickness_m": "m", "slide_width_m": "m",
               "slide_density_kgm3": "kg/m^3", "slope_angle_deg": "deg", "water_depth_m": "m", "distance_m": "m",
               "angle_deg": "deg", "water_density_kgm3": "kg/m^3", "gravity_mps2": "m/s^2",
               "far_bank_angle_deg": "deg", "slide_length_m": "m", "submergence_m": "m"}


def allowed_text(field: str) -> str:
    lo, hi, lo_open, hi_open = INPUT_RANGES[field]
    unit = INPUT_UNITS[field]
    if math.isinf(hi):
        return f"{'>' if lo_open else '>='} {lo:g} {unit}"
    return f"{lo:g} {'<' if lo_open else '<='} value {'<' if hi_open else '<='} {hi:g} {unit}"


def check_inputs(inputs: ScreeningInputs) -> None:
    """Raise :class:`ScreeningInputError` naming the first field outside its allowed range."""
    for field, (lo, hi, lo_open, hi_open) in INPUT_RANGES.items():
        value = getattr(inputs, field)
        if value is None:
            if field in ("distance_m", "far_bank_angle_deg", "slide_length_m", "submergence_m"):
                continue
            raise ScreeningInputError(field, "a value is required")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ScreeningInputError(field, f"{value!r} is not a number") from None
        bad = not math.isfinite(v) or (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi)
        if bad:
            raise ScreeningInputError(field, f"{v:g} is outside the allowed range ({allowed_text(field)})")


# ----------------------------------------------------------------------------- the relations
def dimensionless(speed, volume, thickness, width, rho_s, depth, rho_w=1000.0, g=G_DEFAULT) -> dict:
    """The manual's governing parameters (2nd ed. Sec. 3.2.4): slide Froude number F = Vs/(g h)^(1/2),
    relative thickness S = s/h, relative mass M = rho_s V/(rho_w b h^2), relative density D = rho_s/rho_w,
    relative volume V = V/(b h^2) and relative width B = b/h.  M uses the bulk density and bulk volume, as
    the manual's spreadsheet does (no porosity correction)."""
    return {
        "F": speed / math.sqrt(g * depth),
        "S": thickness / depth,
        "M": rho_s * volume / (rho_w * width * depth ** 2),
        "D": rho_s / rho_w,
        "V": volume / (width * depth ** 2),
        "B": width / depth,
    }


def impulse_product(F: float, S: float, M: float, alpha_deg: float) -> float:
    """Impulse product parameter P = F S^(1/2) M^(1/4) [cos(6/7 alpha)]^(1/2).

    Heller & Hager (2010); manual 2nd ed. Eq. (3.12) (1st ed.: the same relation).  Verified: three
    independent public transcriptions agree; reproduces the manual's Example 1 (P = 0.64) and Example 3,
    Lake Askja (P = 0.49 from F = 0.82, S = 0.26, M = 1.91, alpha = 10.4 deg).  P is linear in F and
    falls as alpha steepens (cos(6/7 alpha) decreases)."""
    c = math.cos(math.radians(6.0 / 7.0 * alpha_deg))
    return F * math.sqrt(S) * M ** 0.25 * math.sqrt(max(c, 0.0))


def solitary_celerity(depth: float, amplitude: float, g: float = G_DEFAULT) -> float:
    """Celerity of the leading (solitary-like) wave c = [g (h + a)]^(1/2), the form the manual uses for
    the 2D maximum and the at-distance wave (2nd ed. Eq. 3.17; numbering from a public transcription).
    Verified: two public transcriptions of the manual agree."""
    return math.sqrt(g * (depth + max(amplitude, 0.0)))


def max_wave_2d(P: float, depth: float, g: float = G_DEFAULT) -> dict:
    """Maximum wave of the 2D (channel) case and where it occurs.

    H_M/h = (5/9) P^(4/5)          manual 2nd ed. Eq. (3.13)
    x_M/h = (11/2) P^(1/2)         Eq. (3.14)
    T_M (g/h)^(1/2) = 9 P^(1/2)    Eq. (3.15)
    a_M/h = (4/9) P^(4/5)          Eq. (3.16), i.e. a_M = (4/5) H_M
    c_M = [g (h + a_M)]^(1/2), L_M = T_M c_M   (Eqs. 3.17, 3.18)

    Verified: identical in three public transcriptions; reproduces the manual's Lake Askja example
    (P = 0.49, h = 138 m: H_M = 43.3 m, x_M = 531 m)."""
    H = 5.0 / 9.0 * P ** 0.8 * depth
    a = 4.0 / 9.0 * P ** 0.8 * depth
    T = 9.0 * math.sqrt(P) * math.sqrt(depth / g)
    c = solitary_celerity(depth, a, g)
    return {"H": H, "a": a, "x": 5.5 * math.sqrt(P) * depth, "T": T, "c": c, "L": T * c}


def wave_at_distance_2d(P: float, depth: float, x: float, g: float = G_DEFAULT) -> dict:
    """Wave of the 2D case at streamwise distance x from the impact (propagation zone, x >= x_M).

    H(x)/h = (3/4) [P (x/h)^(-1/3)]^(4/5)               manual 2nd ed. Eq. (3.19)
    a(x)/h = (3/5) [P (x/h)^(-1/3)]^(4/5)               i.e. a = (4/5) H, as at the maximum
    T(x) (g/h)^(1/2) = 9 [P (x/h)^(5/4)]^(1/4) = 9 P^(1/4) (x/h)^(5/16)
    c(x) = [g (h + a(x))]^(1/2), L(x) = T(x) c(x)

    Verified: H(x) by two public transcriptions (the manual writes its decay as x^(-4/15)); T(x) by one
    transcription checked against the manual's spreadsheet, while another transcription gives
    9 P^(5/16) (x/h)^(1/4): uncertain.  The relations are fitted for x >= x_M and 2.7 <= x/h <= 59.2;
    they do not join the maximum (3.13) at x_M (they cross near P = 0.37)."""
    X = x / depth
    core = (P * X ** (-1.0 / 3.0)) ** 0.8
    H = 0.75 * core * depth
    a = 0.6 * core * depth
    T = 9.0 * (P * X ** 1.25) ** 0.25 * math.sqrt(depth / g)
    c = solitary_celerity(depth, a, g)
    return {"H": H, "a": a, "T": T, "c": c, "L": T * c, "X": X}


def koerner_speed(drop_m: float, slope_deg: float, friction_angle_deg: float, v0_mps: float = 0.0,
                  g: float = G_DEFAULT) -> float:
    """Slide impact speed from the drop of its centroid (Koerner 1976), manual 2nd ed. Eq. (3.5):

        Vs = [2 g dz_sc (1 - tan(delta) cot(alpha))]^(1/2)

    dz_sc: the vertical drop of the slide centroid from its initial position to impact; delta: the dynamic
    bed friction angle; alpha: the slope angle.  The manual chains it over a change of slope by energy
    (Eq. 3.9): Vs^2 = v0^2 + 2 g dz (1 - tan(delta) cot(alpha)), v0 the speed at the slope change; the
    same form takes an initial speed.  Zero where friction holds the slide (Vs^2 <= 0).

    Verified: reproduces the manual's Example 1 (100 m at 70 deg then 150 m at 40 deg, delta = 20 deg:
    41.3 m/s at the change, 58.0 m/s at the water) and Example 2 (110 m at 35 deg: 32.2 m/s), as recorded
    by a public transcription.  The manual's exact wording of dz_sc (to the still-water surface or to the
    slide's first contact with it) could not be read; see :func:`scene_inputs` for the choice made."""
    if drop_m <= 0.0 and v0_mps <= 0.0:
        return 0.0
    a = math.radians(slope_deg)
    work = 2.0 * g * drop_m * (1.0 - math.tan(math.radians(friction_angle_deg)) / math.tan(a))
    return math.sqrt(max(v0_mps ** 2 + work, 0.0))


def runup_mueller(H: float, L: float, depth: float, bank_angle_deg: float) -> Optional[float]:
    """Run-up height of the leading impulse wave on a plane bank or dam face (Mueller 1995), as used by the
    manual (1st ed.):  R/h = 1.25 (90 deg/beta)^(1/5) (H/h)^(5/4) (H/L)^(-3/20).

    NOT VERIFIED: no readable source for this relation or its validity ranges was found; the form is the
    one given in the project brief.  H: wave height at the bank toe, L: its wavelength, beta: bank angle."""
    if H <= 0.0:
        return 0.0
    if not L or L <= 0.0:
        return None
    return 1.25 * (90.0 / bank_angle_deg) ** 0.2 * (H / depth) ** 1.25 * (H / L) ** (-0.15) * depth


def synolakis_limit(bank_angle_deg: float) -> float:
    """Largest relative height H/h of a solitary wave that runs up a plane slope without breaking
    (Synolakis 1987): H/h < 0.8183 (cot beta)^(-10/9).  Verified against one public transcription."""
    cot = 1.0 / math.tan(math.radians(bank_angle_deg))
    if cot <= 0.0:
        return math.inf
    return 0.8183 * cot ** (-10.0 / 9.0)


def runup_synolakis(wave_height: float, depth: float, bank_angle_deg: float) -> float:
    """Run-up of a non-breaking solitary wave on a plane slope (Synolakis 1987):
    R/h = 2.831 (cot beta)^(1/2) (H/h)^(5/4).  H is the solitary wave's height above still water (its crest
    amplitude).  Verified against one public transcription.  Derived for mild slopes; at beta = 90 deg
    cot beta = 0 and the law gives 0, which is not a run-up estimate."""
    cot = 1.0 / math.tan(math.radians(bank_angle_deg))
    return 2.831 * math.sqrt(max(cot, 0.0)) * (max(wave_height, 0.0) / depth) ** 1.25 * depth


def sech(x: float) -> float:
    return 1.0 / math.cosh(x)


def impact_zone_3d(P: float, B: float, alpha_deg: float, depth: float, width: float) -> dict:
    """3D generation (manual 2nd ed., Evers et al. 2019): the impact zone and the initial amplitudes.

    r_0,0deg  = 2.5 (P B cos a')^(1/4) h                 Eq. (3.22), along the slide axis
    r_0,90deg = b/2 + 1.5 (P cos a')^(1/4) h             Eq. (3.23), across it
    r_0(gamma): the ellipse through both                Eq. (3.24)
    a_0,c1 = 0.20 P^(1/2) B^(3/4) (cos a')^(1/4) h       Eq. (3.26), first crest
    a_0,t1 = 0.35 (P B cos a')^(1/2) h                   Eq. (3.27), first trough
    a_0,c2 = 0.14 (P B cos a')^(1/4) h                   Eq. (3.28), second crest
    with a' = 6/7 alpha.  Verified: reproduces the manual's Example 1 (14.4, 22.7, 10.1 m) and Example 2
    (14.4, 23.3, 11.4 m; r_0 = 204 m, 177 m, r_0(80 deg) = 178 m) as recorded by public transcriptions."""
    c = max(math.cos(math.radians(6.0 / 7.0 * alpha_deg)), 0.0)
    return {
        "r0_axis": 2.5 * (P * B * c) ** 0.25 * depth,
        "r0_lateral": 0.5 * width + 1.5 * (P * c) ** 0.25 * depth,
        "a0_c1": 0.20 * math.sqrt(P) * B ** 0.75 * c ** 0.25 * depth,
        "a0_t1": 0.35 * math.sqrt(P * B * c) * depth,
        "a0_c2": 0.14 * (P * B * c) ** 0.25 * depth,
        "cos_alpha_eff": c,
    }


def impact_zone_radius(zone: dict, gamma_deg: float) -> float:
    """r_0(gamma) = [r0^2 r90^2 / (r0^2 sin^2 gamma + r90^2 cos^2 gamma)]^(1/2), manual 2nd ed. Eq. (3.24)."""
    r0, r90 = zone["r0_axis"], zone["r0_lateral"]
    sg, cg = math.sin(math.radians(gamma_deg)), math.cos(math.radians(gamma_deg))
    den = r0 ** 2 * sg ** 2 + r90 ** 2 * cg ** 2
    return math.sqrt(r0 ** 2 * r90 ** 2 / den) if den > 0.0 else r0


def wave_3d(zone: dict, depth: float, r: float, gamma_deg: float) -> dict:
    """Amplitudes at radial distance r and propagation angle gamma beyond the impact zone (r >= r_0(gamma)),
    manual 2nd ed. Eqs. (3.25), (3.29)-(3.31), r* = r - r_0(gamma):

    a_i(r, gamma) = a_0,i exp[-k_i (a_0,i/h)^(-0.3) (r*/h)^(1/2)] sech(c_i gamma/90deg)^(cos a' exp[-0.15 (r*/h)^(1/2)])

    (k, c) = (0.4, 3.2) first crest, (0.4, 3.6) first trough, (0.1, 3.0) second crest.  Verified: reproduces
    the six amplitudes the manual prints for Example 2 (2.8, 5.6, 7.4 m at r = 730 m, gamma = 0; 0.5, 0.9,
    2.2 m at r = 1100 m, gamma = 80 deg).  Inside the impact zone the manual gives no amplitude: None."""
    r0g = impact_zone_radius(zone, gamma_deg)
    r_star = r - r0g
    out = {"r0_gamma": r0g, "r_star": r_star, "inside_impact_zone": r_star < 0.0}
    if r_star < 0.0:
        out.update(first_crest=None, first_trough=None, second_crest=None)
        return out
    q = math.sqrt(r_star / depth)
    expo = zone["cos_alpha_eff"] * math.exp(-0.15 * q)
    f = gamma_deg / 90.0

    def decay(a0, k, c):
        if a0 <= 0.0:
            return 0.0
        return a0 * math.exp(-k * (a0 / depth) ** (-0.3) * q) * sech(c * f) ** expo

    out.update(first_crest=decay(zone["a0_c1"], 0.4, 3.2), first_trough=decay(zone["a0_t1"], 0.4, 3.6),
               second_crest=decay(zone["a0_c2"], 0.1, 3.0))
    return out


def watts_grilli_2d(length_m: float, thickness_m: float, slope_deg: float, submergence_m: float,
                    specific_density: float, g: float = G_DEFAULT, added_mass: float = 1.0,
                    drag: float = 1.0) -> dict:
    """Characteristic 2D tsunami amplitude of a submerged translational slide (Watts et al. 2003, 2005;
    Grilli & Watts 2005), basal friction neglected (their hydroplaning case), C_m = C_d = 1:

        a0 = g sin(theta) (gamma - 1)/(gamma + C_m)                 initial acceleration
        u_t = [g b sin(theta) pi (gamma - 1)/(2 C_d)]^(1/2)          terminal speed
        s0 = u_t^2/a0, t0 = u_t/a0, lambda0 = t0 (g d)^(1/2)         characteristic distance, time, wavelength
        eta_2D = s0 (0.0574 - 0.0431 sin theta) (T/b) (b sin theta/d)^1.25 (1 - exp[-2.2 (gamma - 1)])

    b slide length, T thickness, d initial submergence (water depth over the slide's centre), gamma the
    specific density rho_s/rho_w.  Validity: 5 <= theta <= 30 deg, 0.06 <= d/b <= 1.5, 0.008 <= T/b <= 0.2,
    1.46 <= gamma <= 2.93.  Verified against Geoscience Australia's ANUGA (smf.py, after Watts et al. 2005);
    the papers' equation numbers were not checked."""
    st = math.sin(math.radians(slope_deg))
    gm1 = specific_density - 1.0
    if gm1 <= 0.0 or st <= 0.0:
        return {"amplitude_m": 0.0, "acceleration_mps2": 0.0, "terminal_speed_mps": 0.0,
                "distance_m": None, "time_s": None, "wavelength_m": None}
    a0 = g * st * gm1 / (specific_density + added_mass)
    ut = math.sqrt(g * length_m * st * math.pi * gm1 / (2.0 * drag))
    s0 = ut ** 2 / a0
    t0 = ut / a0
    eta = s0 * (0.0574 - 0.0431 * st) * (thickness_m / length_m) * (length_m * st / submergence_m) ** 1.25 \
        * (1.0 - math.exp(-2.2 * gm1))
    return {"amplitude_m": eta, "acceleration_mps2": a0, "terminal_speed_mps": ut, "distance_m": s0,
            "time_s": t0, "wavelength_m": t0 * math.sqrt(g * submergence_m)}


# ----------------------------------------------------------------------------- screening
def _entry(value, lo, hi, applies_to: str, note: str = "") -> dict:
    inside = value is not None and math.isfinite(value) and (lo is None or value >= lo) and (hi is None or value <= hi)
    out = {"value": value, "range": [lo, hi], "inside": bool(inside), "applies_to": applies_to}
    if note:
        out["note"] = note
    return out


def _finite(obj):
    """None for every non-finite float (JSON has no NaN), recursively."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, bool) or obj is None:
        return obj
    if isinstance(obj, (int, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if hasattr(obj, "item"):  # numpy scalar
        return _finite(obj.item())
    return obj


def screen(inputs: ScreeningInputs) -> dict:
    """Screen one slide: the manual's 2D maximum and at-distance wave, its 3D wave at (r, gamma), run-up on
    the far bank, and (with a slide length and submergence) the submerged-slide amplitude of Watts et al.

    Returns a JSON-serialisable dict (None where a value needs an input that was not given, never NaN).
    Each parameter carries its experimental range in ``validity``; ``inside_validity`` is True when all of
    the 2D generation parameters F, S, M, P, alpha, D and V (and x/h, x >= x_M where a distance is given)
    are inside.  B = b/h is reported but not counted: the 2D relations do not contain it, and a
    per-metre-width (2D) scene has no channel width.  Raises :class:`ScreeningInputError` for an input
    outside its allowed range."""
    check_inputs(inputs)
    g = float(inputs.gravity_mps2)
    h = float(inputs.water_depth_m)
    rho_w = float(inputs.water_density_kgm3)
    alpha = float(inputs.slope_angle_deg)
    nd = dimensionless(inputs.slide_speed_mps, inputs.slide_volume_m3, inputs.slide_thickness_m,
                       inputs.slide_width_m, inputs.slide_density_kgm3, h, rho_w, g)
    P = impulse_product(nd["F"], nd["S"], nd["M"], alpha)
    mx = max_wave_2d(P, h, g)
    validity = {}
    for key in ("F", "S", "M", "P", "alpha_deg", "D", "V"):
        value = P if key == "P" else alpha if key == "alpha_deg" else nd[key]
        validity[key] = _entry(value, *RANGES_2D[key], "2d")
    validity["B"] = _entry(nd["B"], *RANGES_2D["B"], "2d (reported, not in inside_validity)",
                           "b/h of the experiments' channels; the 2D relations do not contain B")

    x = inputs.distance_m
    at = None
    if x is not None:
        at = wave_at_distance_2d(P, h, float(x), g)
        validity["X"] = _entry(at["X"], *RANGES_2D["X"], "2d at distance", "x/h of the at-distance relations")
        validity["x_over_x_M"] = _entry(float(x) / mx["x"] if mx["x"] > 0 else math.inf, 1.0, None,
                                        "2d at distance", "the at-distance relations hold beyond x_M")
    inside_keys = list(INSIDE_VALIDITY_KEYS) + (["X", "x_over_x_M"] if x is not None else [])
    inside_validity = all(validity[k]["inside"] for k in inside_keys)

    # run-up on the far bank: the wave arriving there (at the distance, else the maximum wave)
    beta = inputs.far_bank_angle_deg
    wave = at if at is not None else mx
    runup = syn_r = syn_ok = syn_limit = None
    if beta is not None:
        beta = float(beta)
        runup = runup_mueller(wave["H"], wave["L"], h, beta)
        syn_r = runup_synolakis(wave["a"], h, beta)
        syn_limit = synolakis_limit(beta)
        syn_ok = bool(wave["a"] / h < syn_limit)
        validity["synolakis_H_over_h"] = _entry(wave["a"] / h, 0.0, syn_limit, "run-up (Synolakis)",
                                                "non-breaking limit 0.8183 (cot beta)^(-10/9)")

    # 3D
    zone = impact_zone_3d(P, nd["B"], alpha, h, float(inputs.slide_width_m))
    gamma = float(inputs.angle_deg)
    for key in ("F", "S", "M", "V", "D", "B"):
        validity[f"3d_{key}"] = _entry(nd[key], *RANGES_3D[key], "3d")
    validity["3d_P"] = _entry(P, *RANGES_3D["P"], "3d")
    validity["3d_alpha_deg"] = _entry(alpha, *RANGES_3D["alpha_deg"], "3d")
    validity["3d_gamma_deg"] = _entry(gamma, *RANGES_3D["gamma_deg"], "3d")
    three_d = {
        "r_m": None if x is None else float(x), "gamma_deg": gamma,
        "first_crest_m": None, "first_trough_m": None, "second_crest_m": None,
        "first_crest_at_impact_zone_m": zone["a0_c1"], "first_trough_at_impact_zone_m": zone["a0_t1"],
        "second_crest_at_impact_zone_m": zone["a0_c2"],
        "impact_zone_radius_axis_m": zone["r0_axis"], "impact_zone_radius_lateral_m": zone["r0_lateral"],
        "impact_zone_radius_m": impact_zone_radius(zone, gamma), "r_star_m": None, "inside_impact_zone": None,
        "inside_validity": None,
    }
    if x is not None:
        w3 = wave_3d(zone, h, float(x), gamma)
        three_d.update(first_crest_m=w3["first_crest"], first_trough_m=w3["first_trough"],
                       second_crest_m=w3["second_crest"], r_star_m=w3["r_star"],
                       inside_impact_zone=w3["inside_impact_zone"])
        validity["3d_r_over_h"] = _entry(float(x) / h, *RANGES_3D["r_over_h"], "3d")
        if w3["inside_impact_zone"]:
            three_d["note"] = ("r lies inside the impact zone r_0(gamma), where the manual gives no amplitude; "
                               "the values at its edge are the ones at the impact zone")
    three_d["inside_validity"] = all(v["inside"] for k, v in validity.items() if k.startswith("3d_"))

    # submerged slide (Watts et al.)
    watts = None
    if inputs.slide_length_m is not None and inputs.submergence_m is not None:
        b_len = float(inputs.slide_length_m)
        d = float(inputs.submergence_m)
        gamma_s = float(inputs.slide_density_kgm3) / rho_w
        watts = watts_grilli_2d(b_len, float(inputs.slide_thickness_m), alpha, d, gamma_s, g)
        validity["watts_slope_deg"] = _entry(alpha, *RANGES_WATTS["slope_deg"], "submerged slide")
        validity["watts_d_over_b"] = _entry(d / b_len, *RANGES_WATTS["d_over_b"], "submerged slide")
        validity["watts_T_over_b"] = _entry(float(inputs.slide_thickness_m) / b_len, *RANGES_WATTS["T_over_b"],
                                            "submerged slide")
        validity["watts_gamma"] = _entry(gamma_s, *RANGES_WATTS["gamma"], "submerged slide")
        watts["inside_validity"] = all(v["inside"] for k, v in validity.items() if k.startswith("watts_"))

    result = {
        "F": nd["F"], "S": nd["S"], "M": nd["M"], "P": P, "alpha_deg": alpha,
        "D": nd["D"], "V": nd["V"], "B": nd["B"],
        "wave_height_max_m": mx["H"], "amplitude_max_m": mx["a"], "x_of_max_m": mx["x"],
        "period_max_s": mx["T"], "celerity_max_mps": mx["c"], "wavelength_max_m": mx["L"],
        "wave_height_at_distance_m": None if at is None else at["H"],
        "amplitude_at_distance_m": None if at is None else at["a"],
        "period_at_distance_s": None if at is None else at["T"],
        "celerity_at_distance_mps": None if at is None else at["c"],
        "wavelength_at_distance_m": None if at is None else at["L"],
        "distance_m": None if x is None else float(x),
        "distance_basis": None if x is None else "given",
        "runup_m": runup,
        "synolakis_runup_m": syn_r,
        "synolakis_non_breaking": syn_ok,
        "synolakis_limit_H_over_h": syn_limit,
        "runup_basis": None if beta is None else (
            "the wave at the distance x (its H, a and L = T c there)" if at is not None else
            "maximum wave (H_M, a_M, L_M = T_M c_M): no distance given"),
        "3d": three_d,
        "submerged_slide": watts,
        "validity": validity,
        "inside_validity": bool(inside_validity),
        "inputs": dataclasses.asdict(inputs),
        "not_verified": [
            "Mueller (1995) run-up relation and its validity ranges (the run-up on the far bank)",
            "T(x) exponents: 9 P^(1/4) (x/h)^(5/16) used; one transcription has 9 P^(5/16) (x/h)^(1/4)",
            "the manual's wave-type classification (not computed)",
        ],
        "references": list(REFERENCES),
    }
    return _finite(result)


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


# ----------------------------------------------------------------------------- command line
CLI_FIELDS = ("slide_speed_mps", "slide_volume_m3", "slide_thickness_m", "slide_width_m", "slide_density_kgm3",
              "slope_angle_deg", "water_depth_m", "distance_m", "angle_deg", "far_bank_angle_deg")
REQUIRED_WITHOUT_SCENE = CLI_FIELDS[:7]


def flag(field: str) -> str:
    return "--" + field.replace("_", "-")


GEN_2D = list(INSIDE_VALIDITY_KEYS)
AT_2D = GEN_2D + ["X", "x_over_x_M"]
KEYS_3D = ["3d_F", "3d_S", "3d_M", "3d_V", "3d_D", "3d_B", "3d_P", "3d_alpha_deg", "3d_gamma_deg", "3d_r_over_h"]
KEYS_WATTS = ["watts_slope_deg", "watts_d_over_b", "watts_T_over_b", "watts_gamma"]
ROWS = [  # (key or dotted path, label, unit, validity keys the value depends on)
    ("F", "slide Froude number F", "-", ["F"]),
    ("S", "relative slide thickness S", "-", ["S"]),
    ("M", "relative slide mass M", "-", ["M"]),
    ("D", "relative slide density D", "-", ["D"]),
    ("V", "relative slide volume V", "-", ["V"]),
    ("B", "relative slide width B = b/h (reported only)", "-", ["B"]),
    ("P", "impulse product parameter P", "-", ["P"]),
    ("alpha_deg", "slide impact angle alpha", "deg", ["alpha_deg"]),
    ("wave_height_max_m", "maximum wave height H_M", "m", GEN_2D),
    ("amplitude_max_m", "maximum wave amplitude a_M", "m", GEN_2D),
    ("x_of_max_m", "distance of the maximum x_M", "m", GEN_2D),
    ("period_max_s", "period of the maximum T_M", "s", GEN_2D),
    ("distance_m", "distance x", "m", ["X", "x_over_x_M"]),
    ("wave_height_at_distance_m", "wave height at x", "m", AT_2D),
    ("amplitude_at_distance_m", "wave amplitude at x", "m", AT_2D),
    ("period_at_distance_s", "wave period at x", "s", AT_2D),
    ("celerity_at_distance_mps", "wave celerity at x", "m/s", AT_2D),
    ("runup_m", "run-up on the far bank (Mueller 1995, unverified)", "m", AT_2D),
    ("synolakis_runup_m", "run-up, Synolakis (1987)", "m", AT_2D + ["synolakis_H_over_h"]),
    ("submerged_slide.amplitude_m", "submerged slide amplitude (Watts et al.)", "m", KEYS_WATTS),
]
ROWS_3D = [  # the manual's 3D relations (a slide into a wide basin): printed on request (--3d) for a 2D scene
    ("3d.first_crest_at_impact_zone_m", "3D first crest at the impact zone", "m", KEYS_3D[:-1]),
    ("3d.first_crest_m", "3D first crest at (r, gamma)", "m", KEYS_3D),
    ("3d.first_trough_m", "3D first trough at (r, gamma)", "m", KEYS_3D),
    ("3d.second_crest_m", "3D second crest at (r, gamma)", "m", KEYS_3D),
]
SHORT = {"x_over_x_M": "x/x_M", "X": "x/h", "alpha_deg": "alpha", "synolakis_H_over_h": "a/h at the run-up site",
         "3d_r_over_h": "3D r/h", "3d_alpha_deg": "3D alpha", "3d_gamma_deg": "3D gamma"}
# what the short names stand for, said once under the table where they appear
MEANINGS = {"X": "x/h: the distance over the depth", "x_over_x_M": "x/x_M: the distance over that of the maximum wave",
            "synolakis_H_over_h": "a/h at the run-up site: the wave amplitude there over the depth, against "
                                  "Synolakis' non-breaking limit 0.8183 (cot beta)^(-10/9)",
            "3d_r_over_h": "3D r/h: the radial distance over the depth",
            "B": "B = b/h: the slide width over the depth, reported only (the 2D relations do not contain it)"}


def _get(result, key):
    node = result
    for part in key.split("."):
        if not isinstance(node, dict):
            return None
        node = node.get(part)
    return node


def _short(key: str) -> str:
    if key in SHORT:
        return SHORT[key]
    if key.startswith("3d_"):
        return "3D " + key[3:]
    if key.startswith("watts_"):
        return key[6:].replace("_over_", "/")
    return key


def distinct_digits(value: float, bound: float, sig: int = 3, max_sig: int = 15) -> str:
    """``value`` to ``sig`` significant figures, or to more where that reads the same as ``bound`` (printed as
    ``{bound:g}``) or on the wrong side of it, so that a comparison with the bound shows the difference:
    3.3312 against 3.33 -> '3.331' ('3.331 > 3.33', not '3.33 > 3.33')."""
    value, shown = float(value), float(f"{float(bound):g}")
    side = (value > bound) - (value < bound)
    if not math.isfinite(value) or side == 0:
        return f"{value:.{sig}g}"
    for n in range(sig, max_sig + 1):
        text = f"{value:.{n}g}"
        v = float(text)
        if (v > shown) - (v < shown) == side:
            return text
    return repr(value)


def outside_text(key: str, entry: dict, name: Optional[str] = None) -> str:
    """Why a validity entry is outside its range, in a reader's terms: 'F = 0.523 < 0.86', 'x/h = 2.08 < 2.7'
    (``name``: the name to print, else the short name of ``key``)."""
    value, (lo, hi) = entry.get("value"), (list(entry.get("range") or [None, None]) + [None, None])[:2]
    name = name or _short(key)
    if value is None:
        return f"{name} undefined"
    if lo is not None and value < lo:
        return f"{name} = {distinct_digits(value, lo)} < {lo:g}"
    if hi is not None and value > hi:
        return f"{name} = {distinct_digits(value, hi)} > {hi:g}"
    return f"{name} = {value:.3g}"


def validity_text(validity: dict, keys) -> str:
    """'inside validity range', or 'OUTSIDE validity range (F = 7.2 > 6.83, ...)' for the failing keys."""
    entries = [(k, validity[k]) for k in keys if k in validity]
    if not entries:
        return ""
    bad = [outside_text(key, entry) for key, entry in entries if not entry["inside"]]
    return "inside validity range" if not bad else f"OUTSIDE validity range ({', '.join(bad)})"


def verdict_keys(validity: dict) -> list:
    """The validity keys that decide ``inside_validity`` (see :func:`screen`), in order."""
    return [k for k in list(INSIDE_VALIDITY_KEYS) + ["X", "x_over_x_M"] if k in validity]


def validity_verdict(result: dict) -> str:
    """Whether the 2D relations are used inside their validity ranges, in words: 'yes', or
    'no (F = 0.523 < 0.86, alpha = 20 < 30, ...)'."""
    validity = result.get("validity") or {}
    if result.get("inside_validity"):
        return "yes"
    bad = [outside_text(k, validity[k]) for k in verdict_keys(validity) if not validity[k].get("inside", True)]
    return "no" + (f" ({', '.join(bad)})" if bad else "")


def _table_lines(result, rows, used):
    lines = []
    for key, label, unit, vkeys in rows:
        value = _get(result, key)
        if value is None:
            continue
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        status = validity_text(result["validity"], vkeys)
        used.update(k for k in vkeys + [key] if k in result["validity"] and
                    (k == key or not result["validity"][k]["inside"]))
        lines.append(f"{label:<52} {text:>10} {unit:<4} {status}".rstrip())
    return lines


def format_table(result: dict, three_d: bool = True) -> str:
    """The screening as text: the 2D relations and run-up, each value with its validity, the verdict in words,
    what the short names mean; the 3D relations (a slide into a wide basin) only with ``three_d``."""
    lines, used = [], set()
    if result.get("scene"):
        lines.append(f"scene {result['scene']}: impact speed {result['impact_speed_mps']:.3g} m/s")
        lines.append(f"distance: {result.get('distance_basis')}")
    lines += _table_lines(result, ROWS, used)
    if result.get("synolakis_non_breaking") is not None:
        lines.append(f"{'Synolakis: the wave runs up without breaking':<52} "
                     f"{'yes' if result['synolakis_non_breaking'] else 'no':>10}")
    lines.append(f"inside the formulas' validity ranges (2D): {validity_verdict(result)}")
    three = result.get("3d") or {}
    if three_d:
        block = _table_lines(result, ROWS_3D, used)
        if block or three.get("note"):
            lines.append("")
            lines.append("3D relations (a slide into a wide basin; optional):")
            lines += block
            if three.get("note"):
                lines.append(f"3D: {three['note']}")
    elif any(_get(result, key) is not None for key, *_ in ROWS_3D):
        lines.append("(the relations for a slide into a wide basin are left out for a 2D cross-section: "
                     "--3d adds them)")
    notes = [MEANINGS[k] for k in MEANINGS if k in used]
    if notes:
        lines.append("")
        lines += [f"  {n}" for n in notes]
    return "\n".join(lines)
