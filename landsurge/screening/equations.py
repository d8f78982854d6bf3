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

Pure functions of numbers; a scene's inputs are read by :mod:`landsurge.screening.adapter`, and the table
``landsurge screen`` prints is :mod:`landsurge.screening.text`.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional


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
