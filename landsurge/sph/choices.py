"""The registries of the solver's named choices that are not kernels or integrators (those are
:data:`landsurge.sph.kernels.KERNELS` and :data:`landsurge.sph.integrators.INTEGRATORS`): viscosity, wall model,
density diffusion and density re-initialisation.  Each name maps to its id in the compiled code and its source;
the scene schema's allowed names are these registries' keys (:mod:`landsurge.scenes.schema`), so adding a model
touches its registry, its compiled term and nothing else."""
from __future__ import annotations

from dataclasses import dataclass

from landsurge.sph import layout as L


@dataclass(frozen=True)
class ChoiceSpec:
    """A registered choice: its name in scenes, its id in the compiled code's options, its source."""

    name: str
    option_id: int
    source: str


def _registry(*specs: ChoiceSpec) -> dict[str, ChoiceSpec]:
    return {spec.name: spec for spec in specs}


VISCOSITIES = _registry(
    ChoiceSpec("artificial", L.VISC_ARTIFICIAL, "Monaghan (1992) Annu. Rev. Astron. Astrophys. 30, eq. 4.2"),
    ChoiceSpec("laminar", L.VISC_LAMINAR, "Lo & Shao (2002) Appl. Ocean Res. 24, eq. 9; Morris et al. (1997)"),
    ChoiceSpec("laminar+artificial", L.VISC_LAMINAR_ARTIFICIAL, "both terms, summed"),
    ChoiceSpec("none", L.VISC_NONE, "no viscous term"),
)

WALLS = _registry(
    ChoiceSpec("adami", L.WALL_ADAMI, "Adami, Hu & Adams (2012) J. Comput. Phys. 231, eq. 27 (dummy particles)"),
    ChoiceSpec("dynamic", L.WALL_DYNAMIC, "Crespo, Gomez-Gesteira & Dalrymple (2007) CMC 5 (dynamic boundaries)"),
    ChoiceSpec("lennard_jones", L.WALL_LENNARD_JONES, "Monaghan (1994) J. Comput. Phys. 110, eq. 4.6"),
)

DIFFUSIONS = _registry(
    ChoiceSpec("none", L.DIFF_NONE, "no density diffusion"),
    ChoiceSpec("molteni", L.DIFF_MOLTENI, "Molteni & Colagrossi (2009) Comput. Phys. Commun. 180, eq. 8"),
    ChoiceSpec("fourtakas", L.DIFF_FOURTAKAS, "Fourtakas et al. (2019) Comput. Fluids 190, eq. 13 (first order)"),
    ChoiceSpec("antuono", L.DIFF_ANTUONO, "Antuono, Colagrossi, Marrone & Molteni (2010) Comput. Phys. Commun. 181"),
)

REINITS = _registry(
    ChoiceSpec("none", L.REINIT_NONE, "no re-initialisation"),
    ChoiceSpec("shepard", L.REINIT_SHEPARD, "Panizzo (2004); Gomez-Gesteira et al. (2010) J. Hydraul. Res. 48, eq. 20"),
    ChoiceSpec("mls", L.REINIT_MLS, "Colagrossi & Landrini (2003) J. Comput. Phys. 191, eqs. 18-20"),
)
