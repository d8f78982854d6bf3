"""Scene files: YAML -> validated, frozen :class:`Scene`.

A scene describes a tank (or, later, a valley profile), its water, the solver
choices and the measurements.  Solver choices start from a named preset
(``landsurge/presets/*.yaml``) and are overridden by the scene's ``solver``
block and then by ``--set dotted.key=value`` options.  Every error names the
file, the field (and the ``--set`` option that set it) and the allowed range, and is raised before any work
starts.  YAML is read refusing a key given twice.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
from importlib import resources
from pathlib import Path
from typing import Literal, Optional, get_args

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from landsurge.sph.choices import DIFFUSIONS, REINITS, VISCOSITIES, WALLS
from landsurge.sph.integrators import INTEGRATORS
from landsurge.sph.kernels import KERNELS


class SceneError(ValueError):
    """Bad scene input: the message names the file, the field and what is allowed."""


def _choice(registry: dict):
    """The allowed names of a solver choice: its registry's keys, in the registry's order."""
    return Literal[tuple(registry)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# ----------------------------------------------------------------------------- solver choices
class KernelConfig(Strict):
    name: _choice(KERNELS) = "wendland_c2"
    h_over_dx: float = Field(1.3, ge=1.0, le=2.5, description="smoothing length over particle spacing")


class ViscosityConfig(Strict):
    name: _choice(VISCOSITIES) = "artificial"
    alpha: float = Field(0.02, ge=0.0, le=1.0, description="Monaghan artificial viscosity coefficient")
    nu_m2s: float = Field(1.0e-6, ge=0.0, le=1.0, description="laminar kinematic viscosity")


class EosConfig(Strict):
    gamma: float = Field(7.0, ge=1.0, le=10.0)
    sound_speed_rule: Literal["paper", "explicit"] = "paper"
    sound_speed_coefficient: float = Field(200.0, ge=10.0, le=10000.0,
                                           description="c0 = sqrt(coefficient * g * H) with rule 'paper'")
    c0_mps: Optional[float] = Field(None, gt=0.0, le=2000.0, description="explicit sound speed (rule 'explicit')")

    @model_validator(mode="after")
    def _explicit_needs_c0(self):
        if self.sound_speed_rule == "explicit" and self.c0_mps is None:
            raise ValueError("sound_speed_rule 'explicit' needs c0_mps (> 0, <= 2000 m/s)")
        return self


class WallConfig(Strict):
    name: _choice(WALLS) = "adami"
    pressure_clamp: bool = True
    slip: Literal["free_slip", "no_slip"] = "no_slip"
    viscosity_factor: float = Field(1.0, ge=0.0, le=10.0,
                                    description="scale of the viscous terms between fluid and no-slip walls")
    layers: Optional[int] = Field(None, ge=1, le=8, description="wall particle layers (default: enough for 2h)")
    lj_strength_coefficient: float = Field(5.0, gt=0.0, le=100.0, description="Lennard-Jones D = coefficient * g * H")
    lj_p1: float = Field(12.0, gt=0.0, le=24.0)
    lj_p2: float = Field(4.0, gt=0.0, le=24.0)
    contact_distance_factor: Optional[float] = Field(
        None, ge=0.5, le=1.0, description="dummy/dynamic walls: a Lennard-Jones contact repulsion acts on fluid "
        "closer than this many spacings to a wall particle; None: off in tanks, 0.85 in valley scenes")


class DiffusionConfig(Strict):
    name: _choice(DIFFUSIONS) = "antuono"
    delta: float = Field(0.1, ge=0.0, le=1.0)
    walls: bool = Field(False, description="the diffusion also between fluid and Adami dummy wall particles, with "
                        "the density of their extrapolated pressure (not with dynamic or Lennard-Jones walls); "
                        "False (the default): between fluid particles only; True lowers impact density errors "
                        "but makes still water drift (docs/decisions.md, Density diffusion across the walls)")


class ReinitConfig(Strict):
    name: _choice(REINITS) = "none"
    every_steps: int = Field(30, ge=1, le=100000)


class XsphConfig(Strict):
    epsilon: float = Field(0.0, ge=0.0, le=1.0)


class ShiftingConfig(Strict):
    coefficient: float = Field(0.0, ge=0.0, le=10.0, description="particle shifting (Lind et al. 2012; Skillen et al. "
                               "2013): each step a fluid particle moves by -A h |v| dt grad C, C the particle "
                               "concentration; A is this coefficient (Skillen: 2); 0: off")
    full_divergence: float = Field(1.9, gt=0.0, le=2.0, description="the whole grad C for particles whose "
                                   "divergence of position is at least this (a full kernel: 2 in 2D); below it, down "
                                   "to free_surface.threshold, its part tangential to the free surface (the normal "
                                   "from the antuono diffusion's renormalization); none at the surface")


class FreeSurfaceConfig(Strict):
    threshold: float = Field(1.5, gt=0.0, lt=2.0, description="divergence of position below which a particle is at the surface")
    reset_density: bool = False


class IntegratorConfig(Strict):
    name: _choice(INTEGRATORS) = "symplectic"
    cfl: float = Field(0.2, gt=0.0, le=0.5)
    dt_fixed_s: Optional[float] = Field(None, gt=0.0, le=1.0, description="requested step; capped at the stable step")
    dt_max_s: float = Field(0.01, gt=0.0, le=1.0)


class SolverConfig(Strict):
    kernel: KernelConfig = KernelConfig()
    lattice: Literal["square", "hexagonal", "staggered"] = "square"
    viscosity: ViscosityConfig = ViscosityConfig()
    eos: EosConfig = EosConfig()
    walls: WallConfig = WallConfig()
    density_diffusion: DiffusionConfig = DiffusionConfig()
    density_reinit: ReinitConfig = ReinitConfig()
    xsph: XsphConfig = XsphConfig()
    shifting: ShiftingConfig = ShiftingConfig()
    free_surface: FreeSurfaceConfig = FreeSurfaceConfig()
    integrator: IntegratorConfig = IntegratorConfig()


# ----------------------------------------------------------------------------- geometry and measurements
class TankConfig(Strict):
    length_m: float = Field(gt=0.0, le=10000.0)
    height_m: float = Field(gt=0.0, le=10000.0)
    open_top: bool = True


class WaterBlock(Strict):
    x_min_m: float
    x_max_m: float
    y_min_m: float = 0.0
    y_max_m: float

    @model_validator(mode="after")
    def _ordered(self):
        if not self.x_max_m > self.x_min_m:
            raise ValueError(f"x_max_m ({self.x_max_m}) must be greater than x_min_m ({self.x_min_m})")
        if not self.y_max_m > self.y_min_m:
            raise ValueError(f"y_max_m ({self.y_max_m}) must be greater than y_min_m ({self.y_min_m})")
        return self


class WaterConfig(Strict):
    density_kgm3: float = Field(1000.0, ge=500.0, le=2000.0)
    blocks: list[WaterBlock] = Field([], description="water columns of a tank scene (a valley fills to its level)")


class AbsorbingEndConfig(Strict):
    """The valley is modelled only up to x_m: a vertical wall there, and before it a damping zone that absorbs
    the waves (so the far part of the valley, beyond the last gauge, costs nothing)."""

    x_m: float = Field(description="x where the modelled valley ends (a vertical wall)")
    damping_length_m: float = Field(gt=0.0, le=1.0e5, description="length of the damping zone before the end; "
                                    "about one wavelength takes out half of the reflected wave, two "
                                    "wavelengths about three quarters")
    damping_rate_per_s: Optional[float] = Field(None, gt=0.0, le=1.0e4, description="largest velocity relaxation "
                                                "rate at the end wall (default 10 sqrt(g H) / damping_length_m; "
                                                "with active: no damping unless given)")
    active: bool = Field(False, description="the end wall moves as a piston with the velocity that cancels the "
                         "reflection of the water's elevation eta against it (active absorption, Schaffer & Klopman "
                         "2000), on a flat bed that continues damping_length_m beyond x_m; it takes out the long "
                         "waves that a damping zone shorter than two wavelengths lets through")
    piston_gain: Literal["linear_wave", "long_wave"] = Field(
        "linear_wave", description="with active: 'linear_wave' moves the piston at u = omega eta / F(kd), F the "
        "piston wavemaker's height-to-stroke ratio at the frequency omega of the wave at its face (from the "
        "extrema of eta): 0.82-1 times the long-wave velocity; 'long_wave': u = eta sqrt(g / d) at every frequency, "
        "too fast for waves short for the depth")
    piston_near_field: bool = Field(
        True, description="with piston_gain linear_wave: take the piston's own near field (the evanescent modes "
        "of its uniform motion, E(kd) times its displacement from its mean position, linear wavemaker theory) out "
        "of the eta it reads before the gain, from the wave's second crest or trough on; false reads eta as it is")

    @property
    def damped(self) -> bool:
        """Whether the sponge layer is on: always for a fixed end wall; for a piston only with an explicit rate
        (the piston alone absorbs better: docs/method.md, An absorbing far end)."""
        return not self.active or self.damping_rate_per_s is not None

    @property
    def damping_start_x_m(self) -> float:
        """x where the damping zone begins (the open water ends)."""
        return self.x_m - self.damping_length_m


class SolitaryWaveConfig(Strict):
    """A solitary wave in the water at t = 0 (Synolakis 1987's initial wave): eta = H sech^2(gamma (x - x_s) / d),
    gamma = sqrt(3 H / (4 d)), d the still-water depth under its crest, travelling along -x or +x."""

    kind: Literal["solitary"] = "solitary"
    height_m: float = Field(gt=0.0, le=1.0e4, description="wave height H above the still water")
    crest_x_m: float = Field(description="x of the crest at t = 0 (over water of constant depth: the wave's "
                             "extent, where eta > 5 % of H, must lie over the bed's flat part)")
    direction: Literal["negative_x", "positive_x"] = Field("negative_x", description="the way the wave travels")
    velocity: Literal["mass_flux", "long_wave"] = Field(
        "mass_flux", description="the depth-averaged velocity: 'mass_flux' u = c eta / (d + eta), c = sqrt(g (d + "
        "H)) (a wave of permanent form carries the mass c eta); 'long_wave' u = eta sqrt(g / d) (the NTHMP "
        "benchmark's initial condition); the vertical velocity from continuity in both")


class ValleyConfig(Strict):
    """A valley or reservoir cross-section: ground polyline from the slide's bank to the far bank."""

    profile_m: list[tuple[float, float]] = Field(min_length=2, description="(x, z) ground points, x not decreasing")
    water_level_m: float = Field(description="still-water level z; fills the valley below it between the banks")
    corner_radius_m: float = Field(0.0, ge=0.0, le=1.0e4, description="fillet radius at the profile's kinks")
    absorbing_end: Optional[AbsorbingEndConfig] = Field(None, description="model the valley only up to x_m, "
                                                        "with a damping zone (the far bank is then not modelled)")
    initial_wave: Optional[SolitaryWaveConfig] = Field(None, description="a wave in the water at t = 0 (the "
                                                       "far-bank run-up of a given wave, without a slide)")

    @property
    def model_profile_m(self) -> list[tuple[float, float]]:
        """The profile the SPH model is built on: cut at the absorbing end, where a vertical wall rises to the
        profile's highest point; the whole profile without one."""
        end = self.absorbing_end
        if end is None:
            return [tuple(p) for p in self.profile_m]
        xs = [float(p[0]) for p in self.profile_m]
        zs = [float(p[1]) for p in self.profile_m]
        out = [(x, z) for x, z in zip(xs, zs) if x < end.x_m]
        z_end = self.end_bed_z_m
        out.append((float(end.x_m), z_end))
        x_wall = float(end.x_m)
        if end.active:
            # the piston starts at x_m and runs on a flat bed that continues damping_length_m beyond it and the
            # corner radius more (the fillet of the closing corner), where a fixed wall closes the model (the
            # water never reaches it: the piston stops at its travel limit)
            x_wall = float(end.x_m + end.damping_length_m + self.corner_radius_m)
            out.append((x_wall, z_end))
        out.append((x_wall, max(max(zs), z_end + 1e-9)))
        return out

    @property
    def end_bed_z_m(self) -> float | None:
        """Bed height at the absorbing end (x_m), None without one."""
        import numpy as np

        if self.absorbing_end is None:
            return None
        return float(np.interp(self.absorbing_end.x_m, [p[0] for p in self.profile_m], [p[1] for p in self.profile_m]))


class PrescribedConfig(Strict):
    file: str = Field(description="CSV or xlsx with the slide's distance along the ground against time")
    time_column: str = "time_s"
    position_column: str = "s_m"
    stop_duration_s: Optional[float] = Field(
        None, gt=0.0, le=1.0e4, description="after the file's last sample the slide decelerates uniformly from its "
        "speed there to rest in this time (a record that ends while the slide still moves); without it the slide "
        "stops dead at the last sample")


class SlideConfig(Strict):
    kind: Literal["rigid", "soil"] = "rigid"
    mode: Literal["computed-empirical", "computed-coupled", "prescribed"] = "computed-coupled"
    shape: Literal["rectangle", "wedge", "polygon"] = "rectangle"
    length_m: Optional[float] = Field(None, gt=0.0, le=1.0e4, description="base length along the ground")
    thickness_m: Optional[float] = Field(None, gt=0.0, le=1.0e4, description="height above the base")
    apex_fraction: float = Field(0.5, ge=0.0, le=1.0, description="wedge apex position along the base")
    vertices_m: Optional[list[tuple[float, float]]] = Field(
        None, min_length=3, description="polygon (xi along the base from the rear, eta above it)")
    density_kgm3: float = Field(2000.0, ge=100.0, le=20000.0)
    friction_angle_deg: Optional[float] = Field(None, ge=0.0, lt=90.0)
    friction_coefficient: Optional[float] = Field(None, ge=0.0, le=10.0)
    drag_coefficient: float = Field(1.0, ge=0.0, le=100.0)
    added_mass_coefficient: float = Field(1.0, ge=0.0, le=100.0)
    start_s_m: float = Field(0.0, ge=0.0, description="arc length of the slide's rear along the profile at t = 0")
    initial_speed_mps: float = Field(0.0, ge=0.0, le=500.0)
    slices: int = Field(40, ge=2, le=2000, description="slices of a soil slide")
    prescribed: Optional[PrescribedConfig] = None

    @model_validator(mode="after")
    def _complete(self):
        if self.shape in ("rectangle", "wedge") and (self.length_m is None or self.thickness_m is None):
            raise ValueError(f"a {self.shape} slide needs length_m and thickness_m (> 0 m)")
        if self.shape == "polygon" and self.vertices_m is None:
            raise ValueError("a polygon slide needs vertices_m: [[xi, eta], ...] with its base on eta = 0")
        if self.friction_angle_deg is not None and self.friction_coefficient is not None:
            raise ValueError("give friction_angle_deg or friction_coefficient, not both")
        if self.mode == "prescribed" and self.prescribed is None:
            raise ValueError("mode 'prescribed' needs prescribed: {file: ..., time_column, position_column}")
        return self

    @property
    def mu(self) -> float:
        if self.friction_coefficient is not None:
            return float(self.friction_coefficient)
        return math.tan(math.radians(self.friction_angle_deg or 0.0))


class GaugeConfig(Strict):
    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=40)
    x_m: float


class ResolutionConfig(Strict):
    dx_m: Optional[float] = Field(None, gt=0.0, le=100.0, description="particle spacing (or give fidelity)")
    fidelity: Optional[Literal["screening", "draft", "standard", "fine"]] = Field(
        None, description="a named resolution instead of dx_m: dx = min(H/40, T/10) / r with r = 0.5 (draft), "
        "1 (standard), 2 (fine); screening: the empirical equations only, no SPH (see landsurge.scenes.fidelity)")

    @model_validator(mode="after")
    def _one_of(self):
        # a resolved scene (scene.json) has both: the fidelity and the spacing it gave; scene files give one,
        # which scene_from_dict checks before validation
        if self.dx_m is None and self.fidelity is None:
            raise ValueError("give dx_m (a spacing in metres) or fidelity (screening, draft, standard, fine)")
        return self


class TimeConfig(Strict):
    t_end_s: float = Field(gt=0.0, le=1.0e5)
    output_interval_s: float = Field(0.005, gt=0.0, le=100.0, description="probe and energy sampling interval")


class ProbeConfig(Strict):
    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=40)
    kind: Literal["pressure", "front", "elevation"]
    x_m: Optional[float] = None
    y_m: Optional[float] = None
    face_m: float = Field(0.0, ge=0.0, le=100.0, description=(
        "pressure probes: length of the sensor's face, centred on (x_m, y_m) and lying along face_axis; the "
        "reading is the mean pressure over the face (0: a point)"))
    face_axis: Optional[Literal["x", "y"]] = Field(None, description=(
        "direction of the sensor's face: y along a side wall, x along the bed"))

    @model_validator(mode="after")
    def _position(self):
        if self.kind == "pressure" and (self.x_m is None or self.y_m is None):
            raise ValueError("a pressure probe needs x_m and y_m")
        if self.face_m > 0.0 and self.kind != "pressure":
            raise ValueError("face_m is for pressure probes only")
        if self.face_m > 0.0 and self.face_axis is None:
            raise ValueError("a sensor face (face_m > 0) needs face_axis: y along a side wall, x along the bed")
        if self.kind == "elevation" and self.x_m is None:
            raise ValueError("an elevation probe needs x_m")
        return self

    @property
    def unit(self) -> str:
        return "Pa" if self.kind == "pressure" else "m"

    @property
    def column(self) -> str:
        return f"{self.name}_{self.unit}"


class ExperimentConfig(Strict):
    """Experimental data overlaid on a probe: dataset columns and their dimensionless scaling."""

    probe: str
    dataset: str
    time_column: str
    value_column: str
    length_scale_m: float = Field(gt=0.0)
    time_scaling: Literal["t*sqrt(g/L)", "t*sqrt(2g/L)"] = "t*sqrt(g/L)"
    value_scaling: Literal["p/(rho*g*L)", "x/L"] = "p/(rho*g*L)"
    where: Optional[dict[str, str]] = None
    label: str = "experiment"
    length_symbol: str = Field("L", pattern=r"^[A-Za-z][A-Za-z0-9_]{0,7}$",
                               description="the symbol the plot axes give length_scale_m (the scalings' L), "
                                           "e.g. H for the water height, a for a column's width")


class OutputConfig(Strict):
    snapshot_interval_s: Optional[float] = Field(None, gt=0.0, description="VTK particle snapshots (None: off)")
    snapshot_times_s: list[float] = Field([], description="times of the particle snapshot figures (PNG)")
    animation_frames: int = Field(120, ge=0, le=5000, description="frames of the particle animation over the "
                                  "run (frames.npz, animation.gif/mp4; 0: off)")
    progress: bool = True


class Scene(Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=80)
    description: str = ""
    preset: Literal["default", "seed"] = "default"
    gravity_mps2: float = Field(9.81, gt=0.0, le=100.0)
    tank: Optional[TankConfig] = None
    valley: Optional[ValleyConfig] = None
    slide: Optional[SlideConfig] = None
    gauges: list[GaugeConfig] = []
    water: WaterConfig = WaterConfig()
    resolution: ResolutionConfig
    time: TimeConfig
    solver: SolverConfig = SolverConfig()
    probes: list[ProbeConfig] = []
    experiments: list[ExperimentConfig] = []
    output: OutputConfig = OutputConfig()

    @model_validator(mode="after")
    def _one_geometry(self):
        if (self.tank is None) == (self.valley is None):
            raise ValueError("a scene needs exactly one of tank (with water.blocks) or valley (a ground profile)")
        if self.tank is not None and not self.water.blocks:
            raise ValueError("a tank scene needs water.blocks (at least one)")
        if self.slide is not None and self.valley is None:
            raise ValueError("a slide needs a valley profile to slide on")
        return self

    @property
    def water_depth_m(self) -> float:
        """Largest initial water depth H (used by the sound-speed rule and the Lennard-Jones strength)."""
        if self.valley is not None:
            return self.valley.water_level_m - min(z for _, z in self.valley.profile_m)
        return max(b.y_max_m - b.y_min_m for b in self.water.blocks)

    def sound_speed_mps(self) -> float:
        eos = self.solver.eos
        if eos.sound_speed_rule == "explicit":
            return float(eos.c0_mps)
        return math.sqrt(eos.sound_speed_coefficient * self.gravity_mps2 * self.water_depth_m)

    def content_hash(self) -> str:
        """SHA-256 of the resolved scene: identical inputs give identical hashes."""
        text = json.dumps(self.model_dump(mode="json"), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


# ----------------------------------------------------------------------------- loading
class DuplicateKeyError(yaml.constructor.ConstructorError):
    """A key given twice in one YAML mapping: ``path`` is its dotted path (list items by index), ``first`` and
    ``second`` the marks (line, column, 0-based) of the two keys."""

    def __init__(self, path: str, first, second):
        self.path, self.first, self.second = path, first, second
        super().__init__(None, None, f"key {path} given twice (lines {first.line + 1} and {second.line + 1})", second)


class UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses a key given twice in one mapping: plain YAML keeps the last value
    without a word, so a scene would run with a value its author may not have meant.  Keys merged in with
    ``<<`` may be overridden, as YAML intends."""

    def construct_document(self, node):
        self._check_unique_keys(node, [], set())
        return super().construct_document(node)

    def _check_unique_keys(self, node, path: list[str], seen: set) -> None:
        if id(node) in seen:  # an alias of a node already checked
            return
        seen.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            for k, item in enumerate(node.value):
                self._check_unique_keys(item, path + [str(k)], seen)
            return
        if not isinstance(node, yaml.MappingNode):
            return
        first_marks: dict = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                continue
            try:
                key = self.construct_object(key_node)
                hash(key)
            except Exception:  # noqa: BLE001 - a key that does not construct is reported by the construction
                continue
            here = path + [str(key)]
            if key in first_marks:
                raise DuplicateKeyError(".".join(here), first_marks[key], key_node.start_mark)
            first_marks[key] = key_node.start_mark
            self._check_unique_keys(value_node, here, seen)


def load_yaml_text(text: str):
    """YAML text as Python data, refusing duplicate keys (:class:`DuplicateKeyError`); used for every scene,
    preset, ``--set`` value and table cell, so that no value is dropped silently."""
    return yaml.load(text, Loader=UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass


def load_preset(name: str) -> dict:
    path = resources.files("landsurge") / "presets" / f"{name}.yaml"
    if not path.is_file():
        raise SceneError(f"unknown preset {name!r}; allowed: default, seed")
    try:
        return load_yaml_text(path.read_text())
    except DuplicateKeyError as err:
        raise SceneError(f"preset {name!r} ({path}): field solver.{err.path}: given twice, on lines "
                         f"{err.first.line + 1} and {err.second.line + 1}") from None


def deep_merge(base: dict, override: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def parse_assignment(text: str, label: str = "--set") -> tuple[list[str], object]:
    """'solver.kernel.name=quadratic' -> (['solver', 'kernel', 'name'], 'quadratic'), value parsed as YAML;
    ``label`` names where the assignment came from in errors."""
    if "=" not in text:
        raise SceneError(f"{label} {text!r}: expected dotted.key=value")
    key, raw = text.split("=", 1)
    parts = [p for p in key.strip().split(".") if p]
    if not parts:
        raise SceneError(f"{label} {text!r}: empty key")
    if not raw.strip():
        return parts, None
    try:
        return parts, load_yaml_text(raw)
    except DuplicateKeyError as err:
        raise SceneError(f"{label} {text!r}: field {'.'.join(parts)}.{err.path}: key given twice in the value") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at character {mark.column + 1} of the value" if mark is not None else ""
        reason = getattr(err, "problem", None) or " ".join(str(err).split())
        raise SceneError(f"{label} {text!r}: the value is not valid YAML: {reason}{where}") from None


def apply_assignment(data: dict, parts: list[str], value, label: str = "--set") -> None:
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if child is None:
            child = {}
            node[part] = child
        if not isinstance(child, dict):
            raise SceneError(f"{label} {'.'.join(parts)}: {part!r} is not a section")
        node = child
    node[parts[-1]] = value


def _model_of(parts) -> Optional[type]:
    """The scene model a location leads to (list indices skipped), or None where it leads to no model."""
    model = Scene
    for part in parts:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part) if model is not None else None
        if field is None:
            return None
        model, stack = None, [field.annotation]
        while stack:  # unwrap Optional[...], list[...] and unions down to a model class
            ann = stack.pop()
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                model = ann
                break
            stack.extend(get_args(ann))
    return model


def _model_at(loc) -> Optional[type]:
    """The scene model whose field a location's last part names (list indices skipped), or None."""
    return _model_of(loc[:-1])


def _field_at(loc):
    """The pydantic field a location names, or None (a list item, an unknown key)."""
    if not loc or not isinstance(loc[-1], str):
        return None
    model = _model_at(loc)
    return model.model_fields.get(loc[-1]) if model is not None else None


def _unknown_key_message(loc) -> str:
    """'unknown key', with the closest allowed key and the allowed ones of that section."""
    model = _model_at(loc)
    if model is None or not loc or not isinstance(loc[-1], str):
        return "unknown key"
    allowed = sorted(model.model_fields)
    close = difflib.get_close_matches(loc[-1], allowed, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown key{hint} (allowed: {', '.join(allowed)})"


def _allowed_range(loc) -> str:
    """' (allowed 100 <= value <= 20000 kg/m^3)' from the bounds of the field at ``loc``; '' without bounds."""
    from landsurge.scenes.fields import bounds_text, unit_of

    field = _field_at(loc)
    if field is None:
        return ""
    numeric = [m for m in field.metadata if any(getattr(m, a, None) is not None for a in ("ge", "gt", "le", "lt"))]
    text = bounds_text(numeric)
    unit = unit_of(str(loc[-1]))
    return f" (allowed {text}{' ' + unit if unit else ''})" if text else ""


def _choices_of(loc, ctx: dict) -> str:
    """The allowed choices of a Literal field, 'a, b, c' (pydantic's own list where the field is not found)."""
    field = _field_at(loc)
    stack = [field.annotation] if field is not None else []
    while stack:
        ann = stack.pop()
        args = get_args(ann)
        if args and all(isinstance(a, str) for a in args):
            return ", ".join(args)
        stack.extend(a for a in args if a is not type(None))
    return str(ctx.get("expected", "")).replace("'", "")


def _describe(value) -> str:
    """A short description of a value's kind, for messages that must not echo a whole mapping or list."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true or false"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return f"text {_short(value)}"
    if isinstance(value, dict):
        keys = [str(k) for k in value]
        shown = ", ".join(keys[:5]) + (", ..." if len(keys) > 5 else "")
        return f"a mapping with {shown}" if keys else "an empty mapping"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} entries" if len(value) != 1 else "a list of 1 entry"
    return type(value).__name__


def _short(value, limit: int = 60) -> str:
    """repr of a value, cut to about ``limit`` characters."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return text[:limit - 4] + ("...'" if isinstance(value, str) else "...")


def _got(value) -> str:
    """The value a message shows: short scalars as written, mappings and lists by their kind."""
    if isinstance(value, (dict, list, tuple)):
        return _describe(value)
    return _short(value)


_NUMBER_ERRORS = {"float_parsing": "a number", "float_type": "a number", "int_parsing": "a whole number",
                  "int_type": "a whole number", "int_from_float": "a whole number", "finite_number": "a finite number"}
_BOUND_ERRORS = {"greater_than": ("gt", "greater than"), "greater_than_equal": ("ge", "greater than or equal to"),
                 "less_than": ("lt", "less than"), "less_than_equal": ("le", "less than or equal to")}
_STRUCTURE_ERRORS = {"model_type", "model_attributes_type", "dict_type", "mapping_type", "list_type", "tuple_type",
                     "iterable_type"}


def _field_message(item: dict) -> tuple[str, Optional[str]]:
    """(what the field must be, the got-value text or None) of one pydantic error, in the field's own words."""
    kind, loc, ctx, value = item["type"], item["loc"], item.get("ctx") or {}, item.get("input")
    if kind == "missing":
        return "required field missing", None
    if kind == "extra_forbidden":
        return _unknown_key_message(loc), _got(value)
    if kind in _NUMBER_ERRORS:
        return f"must be {_NUMBER_ERRORS[kind]}{_allowed_range(loc)}", _got(value)
    if kind in _BOUND_ERRORS:
        key, words = _BOUND_ERRORS[kind]
        bound = ctx.get(key)
        bound = f"{bound:g}" if isinstance(bound, (int, float)) else str(bound)
        return f"must be {words} {bound}{_allowed_range(loc)}", _got(value)
    if kind == "literal_error":
        return f"must be one of: {_choices_of(loc, ctx)}", _got(value)
    if kind in ("bool_parsing", "bool_type"):
        return "must be true or false", _got(value)
    if kind in ("string_type", "string_sub_type"):
        return "must be text", _describe(value)
    if kind == "string_pattern_mismatch":
        return f"must match the pattern {ctx.get('pattern')}", _got(value)
    if kind == "string_too_long":
        return f"must have at most {ctx.get('max_length')} characters", _got(value)
    if kind in ("too_short", "too_long"):
        limit = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        words = "at least" if kind == "too_short" else "at most"
        return f"must have {words} {limit} entries", _describe(value)
    if kind in _STRUCTURE_ERRORS:
        model = _model_of(loc)
        if kind in ("list_type", "tuple_type", "iterable_type"):
            return "must be a list", _describe(value)
        keys = f" with {', '.join(model.model_fields)}" if model is not None else ""
        return f"must be a mapping{keys}", _describe(value)
    msg = item["msg"]
    if kind in ("value_error", "assertion_error"):
        msg = re.sub(r"^(Value|Assertion) error, ", "", msg)
        # a model's own check names its fields in its text; its input is the whole section
        return msg, None if isinstance(value, (dict, list, tuple)) else _got(value)
    return msg[:1].lower() + msg[1:], _got(value)


def format_validation_error(source: str, err: ValidationError) -> str:
    """'SOURCE: invalid scene' and one line per problem: the field's dotted path, what it must be (its allowed
    range or choices), and the value given (mappings and lists by their kind)."""
    lines = [f"{source}: invalid scene"]
    for item in err.errors():
        loc = ".".join(str(p) for p in item["loc"]) or "(top level)"
        msg, got = _field_message(item)
        lines.append(f"  field {loc}: {msg}" + (f" (got {got})" if got is not None else ""))
    return "\n".join(lines)


_FIELD_RE = re.compile(r"field ([A-Za-z0-9_.]+):")


def name_override_origins(message: str, assignments: list[tuple[str, str]], label: str) -> str:
    """A scene error's ``field X:`` parts say which assignment set X: ``assignments`` are (dotted key, where it
    came from, e.g. '--set X=V' or '--dx 0.5'); '(from --set X=V)' where the assignment set X or a section
    holding it (the last one given wins, as when applied), '(with --set X.Y=V)' where the error is about a
    section the assignment changed."""

    def annotate(match):
        name = match.group(1)
        setting = [text for key, text in assignments if name == key or name.startswith(key + ".")]
        if setting:
            return f"field {name} (from {setting[-1]}):"
        inside = [text for key, text in assignments if key.startswith(name + ".")]
        if inside:
            return f"field {name} (with {', '.join(inside)}):"
        return match.group(0)

    return _FIELD_RE.sub(annotate, message)


def scene_from_dict(data: dict, source: str = "<scene>", overrides: Optional[list] = None,
                    override_source: Optional[str] = "--set") -> Scene:
    """Validate a scene mapping (preset merged, then ``overrides``) and check its geometry.

    An error about a field that an override set names the override, ``(from --set key=value)``, so that it is
    not looked for in the file; ``override_source`` is that label (None: errors name only the field, for callers
    that report the origin themselves, as the batch does with the table's row and column)."""
    if not isinstance(data, dict):
        raise SceneError(f"{source}: a scene must be a mapping of keys to values")
    data = copy.deepcopy(data)
    label = override_source or "override"
    assignments = []
    for item in overrides or []:
        # an override is 'key=value', or ('key=value', 'the option it came from', e.g. '--dx 0.5')
        text, origin = item if isinstance(item, tuple) else (item, None)
        parts, value = parse_assignment(text, origin or label)
        apply_assignment(data, parts, value, origin or label)
        assignments.append((".".join(parts), origin or f"{label} {text.strip()}"))
        # a spacing and a fidelity replace each other: the later assignment wins
        other = {("resolution", "dx_m"): "fidelity", ("resolution", "fidelity"): "dx_m"}.get(tuple(parts))
        if other is not None and value is not None and isinstance(data.get("resolution"), dict):
            data["resolution"].pop(other, None)
    try:
        return _validated_scene(data, source)
    except SceneError as err:
        if override_source is None or not assignments:
            raise
        raise SceneError(name_override_origins(str(err), assignments, override_source)) from None


def _validated_scene(data: dict, source: str) -> Scene:
    """The scene of a mapping with its overrides applied: preset merged, validated, geometry checked."""
    preset_name = data.get("preset", "default")
    if preset_name not in ("default", "seed"):
        raise SceneError(f"{source}: field preset: {preset_name!r} is not one of: default, seed")
    solver = data.get("solver") or {}
    if not isinstance(solver, dict):
        raise SceneError(f"{source}: field solver: must be a mapping (got {_describe(solver)})")
    data["solver"] = deep_merge(load_preset(preset_name), solver)
    res = data.get("resolution")
    if isinstance(res, dict) and res.get("dx_m") is not None and res.get("fidelity") is not None:
        raise SceneError(f"{source}: field resolution: give dx_m (a spacing in metres) or fidelity (screening, "
                         f"draft, standard, fine), not both (got dx_m = {res['dx_m']!r} and fidelity = "
                         f"{res['fidelity']!r})")
    try:
        scene = Scene.model_validate(data)
    except ValidationError as err:
        raise SceneError(format_validation_error(source, err)) from None
    if scene.resolution.fidelity is not None:
        scene = resolve_fidelity(scene, source)
    from landsurge.scenes.checks import check_geometry, check_valley

    if scene.valley is not None:
        check_valley(scene, source)
    else:
        check_geometry(scene, source)
    return scene


def resolve_fidelity(scene: Scene, source: str) -> Scene:
    """A named fidelity becomes a spacing: dx = min(H/40, T/10) / r (``landsurge.scenes.fidelity``); screening keeps
    the draft spacing for the geometry checks (it runs no SPH)."""
    from landsurge.scenes.fidelity import PRESET_LEVELS, dx_for_level, scene_lengths

    name = scene.resolution.fidelity
    if name == "screening" and scene.slide is None:
        raise SceneError(f"{source}: field resolution.fidelity: 'screening' needs a slide scene (the empirical "
                         f"impulse-wave equations); allowed for this scene: draft, standard, fine")
    depth, thickness = scene_lengths(scene)
    dx = dx_for_level(depth, thickness, PRESET_LEVELS.get(name, PRESET_LEVELS["draft"]))
    return scene.model_copy(update={"resolution": ResolutionConfig.model_construct(dx_m=float(dx), fidelity=name)})


def load_scene(path, overrides: Optional[list] = None, override_source: Optional[str] = "--set") -> Scene:
    """The validated scene of a YAML file with ``overrides`` (``dotted.key=value``, or (that, the option it came
    from)) applied; errors name the
    file, the field and what is allowed (and the override that set the field: see :func:`scene_from_dict`)."""
    path = Path(path)
    return scene_from_dict(scene_file_data(path), str(path), overrides, override_source)


def scene_file_data(path) -> dict:
    """A scene file's raw mapping, with a prescribed-motion file found next to the scene file (for a variant of a
    scene built in code before :func:`scene_from_dict` validates it); errors as :func:`load_scene`'s."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: scene file not found")
    try:
        data = load_yaml_text(path.read_text())
    except DuplicateKeyError as err:
        raise SceneError(f"{path}: field {err.path}: given twice, on lines {err.first.line + 1} and "
                         f"{err.second.line + 1} (a key may appear once in its section; YAML would keep only the "
                         f"last value: remove one)") from None
    except yaml.YAMLError as err:
        raise SceneError(f"{path}: not valid YAML: {err}") from None
    slide = data.get("slide") if isinstance(data, dict) else None
    presc = slide.get("prescribed") if isinstance(slide, dict) else None
    if isinstance(presc, dict) and isinstance(presc.get("file"), str) and not Path(presc["file"]).is_absolute():
        presc["file"] = str((path.parent / presc["file"]).resolve())
    return data
