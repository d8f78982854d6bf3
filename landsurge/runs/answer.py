"""When a valley run's answer is known (``time.stop: answer_known``), so that the run stops there instead of at a
guessed end time.

A slide's answer is the wave it makes and its run-up on the far bank.  Both are known once

1. the slide has come to rest (its speed below SLIDE_AT_REST_FRACTION of its largest, or held at the profile's
   end) or has left the water after entering it: it feeds the waves no more energy;
2. the run-up on the far bank has passed its maximum: it has fallen at least ``stop_runup_recede_fraction`` of
   it below, or it has stayed under it for as long as it took to rise to it (from the first output at a tenth of
   the maximum: a film of water left on the bank keeps the contact line high after the wave has gone back down);
   a far bank that is not modelled, an absorbing end, has no run-up to wait for;
3. the wave energy in the open water (the water's kinetic energy there plus the surface's potential energy
   1/2 rho g sum eta^2 dx, per metre width) has fallen below ``stop_energy_fraction`` of its peak: a later wave
   carries at most that fraction of the peak's energy, so its amplitude is at most about the square root of the
   fraction of the highest wave's (half at the default 0.25) and its run-up lower than the one recorded.  Water
   in a closed reservoir sloshes long after the waves have run up, so a small fraction would keep a run going
   long after its answer is known (docs/studies.md).

All three are checked at every output time; the run ends at the first output where all hold (and at t_end_s
at the latest, with the criteria still open named in the summary).
"""
from __future__ import annotations

import math

# the slide is at rest when its speed is below this fraction of the largest it reached
SLIDE_AT_REST_FRACTION = 0.01
# a run-up under this many particle spacings is not resolved: it cannot be seen to peak and recede, and the
# wave-energy criterion alone says when it is over
RUNUP_RESOLVED_SPACINGS = 2.0


class AnswerWatch:
    """The three criteria over a run's outputs; :meth:`update` returns True at the first output where all hold."""

    def __init__(self, *, energy_fraction: float, recede_fraction: float, spacing_m: float, has_slide: bool,
                 far_bank: bool):
        self.energy_fraction = float(energy_fraction)
        self.recede_fraction = float(recede_fraction)
        self.spacing = float(spacing_m)
        self.has_slide = has_slide
        self.far_bank = far_bank
        self.energy_peak = 0.0
        self.energy_peak_time = None
        self.runup_max = -math.inf
        self.runup_max_time = None
        self._runup_t = []
        self._runup = []
        self.met_time = {"slide": None if has_slide else 0.0, "runup": None if far_bank else 0.0, "energy": None}
        self.state = {"slide": not has_slide, "runup": not far_bank, "energy": False}
        self.stopped_time = None

    def update(self, t: float, *, wave_energy: float, runup_m: float, slide_speed: float | None = None,
               slide_max_speed: float | None = None, slide_at_end: bool = False, slide_in_water: bool = True,
               slide_has_entered: bool = False) -> bool:
        if wave_energy > self.energy_peak:
            self.energy_peak, self.energy_peak_time = float(wave_energy), t
        if math.isfinite(runup_m):
            self._runup_t.append(t)
            self._runup.append(float(runup_m))
            if runup_m > self.runup_max:
                self.runup_max, self.runup_max_time = float(runup_m), t
        if self.has_slide:
            at_rest = slide_at_end or (slide_max_speed is not None and slide_max_speed > 0.0 and
                                       slide_speed is not None and slide_speed <= SLIDE_AT_REST_FRACTION * slide_max_speed)
            self._set("slide", at_rest or (slide_has_entered and not slide_in_water), t)
        self._set("energy", self.energy_peak > 0.0 and wave_energy < self.energy_fraction * self.energy_peak, t)
        if self.far_bank:
            if self.runup_max >= RUNUP_RESOLVED_SPACINGS * self.spacing:
                receded = math.isfinite(runup_m) and runup_m <= (1.0 - self.recede_fraction) * self.runup_max
                held = t > self.runup_max_time and t - self.runup_max_time >= self.runup_rise_time()
                self._set("runup", receded or held, t)
            else:  # too small to see it peak: over when the waves are
                self._set("runup", self.state["energy"], t)
        if all(self.state.values()):
            if self.stopped_time is None:
                self.stopped_time = t
            return True
        return False

    def runup_rise_time(self) -> float:
        """How long the run-up took to rise to its maximum: from the first output at a tenth of it."""
        first = next(tt for tt, r in zip(self._runup_t, self._runup) if r >= 0.1 * self.runup_max)
        return self.runup_max_time - first

    def _set(self, name, value, t):
        self.state[name] = bool(value)
        if value and self.met_time[name] is None:
            self.met_time[name] = t
        elif not value:
            self.met_time[name] = None

    def open_criteria(self) -> list[str]:
        names = {"slide": "the slide has not come to rest or left the water",
                 "runup": f"the run-up has not fallen {self.recede_fraction:.0%} below its maximum, nor stayed under it "
                          f"for as long as it took to rise",
                 "energy": f"the wave energy in the open water is still above {self.energy_fraction:g} of its peak"}
        return [names[k] for k, ok in self.state.items() if not ok]

    def summary(self, t_end_s: float, t_now_s: float) -> dict:
        """stop_reason and when each criterion was met (``t_now_s``: where the run ended)."""
        if self.stopped_time is None and t_now_s < t_end_s - 1e-12:
            reason = (f"stopped at t = {t_now_s:.4g} s (see status) before the answer was known: "
                      + "; ".join(self.open_criteria()))
        elif self.stopped_time is not None:
            reason = (f"answer known at t = {self.stopped_time:.4g} s: the slide at rest or out of the water"
                      + (", the run-up past its maximum" if self.far_bank else "")
                      + f", the wave energy in the open water under {self.energy_fraction:g} of its peak")
        else:
            reason = (f"t_end_s = {t_end_s:g} s reached before the answer was known: "
                      + "; ".join(self.open_criteria()))
        return {"stop": "answer_known", "stop_reason": reason, "answer_known": self.stopped_time is not None,
                "answer_known_time_s": self.stopped_time,
                "answer_criteria_met_s": {"slide_settled": self.met_time["slide"] if self.has_slide else None,
                                          "runup_receded": self.met_time["runup"] if self.far_bank else None,
                                          "wave_energy_below_fraction": self.met_time["energy"]},
                "wave_energy_peak_J_per_m": self.energy_peak, "wave_energy_peak_time_s": self.energy_peak_time,
                "stop_energy_fraction": self.energy_fraction,
                "stop_runup_recede_fraction": self.recede_fraction}
