"""Wave heights of one wave from a gauge record, by the zero up-crossing method.

The height engineers use for a landslide impulse wave, and the one of the empirical relations (Heller, Hager &
Minor 2009, the wave height H = a_c + a_t of a wave: its crest amplitude plus the amplitude of the trough that
follows it), is that of one wave, not the record's maximum minus its minimum, which may take the crest of one
wave and the trough of another.  A record is cut into waves at its zero up-crossings (IAHR list of sea state
parameters, 1989: a wave runs from one up-crossing of the mean level to the next), so each wave is a crest and
the trough after it.

Crossings are counted with a hysteresis band about the still level: the record must pass from below -band to
above +band for an up-crossing, so that the ripples of a particle record about the level (the gauge reads the
top of a particle lattice) do not split a crest from its own trough.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# the hysteresis band: this fraction of the record's largest |eta|, and at least BAND_MIN_SPACINGS particle
# spacings (the gauge's own resolution)
BAND_FRACTION = 0.05
BAND_MIN_SPACINGS = 0.1

# a maximum reached this close to the end of the run may still be rising
PEAK_AT_END_FRACTION = 0.05

#: ``runup_status`` of a valley run, and what each means for ``max_runup_m``
RUNUP_STATUS = {
    "ok": "the run-up peaked within the run, below the top of the modelled far bank",
    "overtopped": "the water reached the top of the modelled far bank and went over it: max_runup_m is a lower "
                  "bound (raise the bank in the scene)",
    "not_peaked": "the largest run-up came in the last 5 % of the run: it may still have been rising (run longer)",
    "not_modelled": "the valley ends at an absorbing end: the far bank is not modelled",
    "no_water": "no water reached the far bank",
}

DEFINITION = ("one wave's height: a crest and the trough that follows it (zero up-crossing; Heller et al. 2009's "
              "H = a_c + a_t)")


@dataclass(frozen=True)
class Wave:
    """One wave of a record: its crest, the trough after it and their times; ``complete`` is False for the last
    wave when the record ends in its trough, before the elevation has come back up to the level (the trough may
    be deeper)."""

    crest_m: float
    crest_time_s: float
    trough_m: float
    trough_time_s: float
    complete: bool

    @property
    def height_m(self) -> float:
        return self.crest_m - self.trough_m


def hysteresis_band(eta, spacing_m: float = 0.0) -> float:
    """The band about the still level within which a record's wiggles are not crossings."""
    eta = np.asarray(eta, dtype=float)
    peak = float(np.max(np.abs(eta))) if eta.size else 0.0
    return max(BAND_FRACTION * peak, BAND_MIN_SPACINGS * spacing_m)


def zero_upcrossing_waves(time_s, eta_m, band_m: float) -> list[Wave]:
    """The waves of a record ``eta_m(time_s)`` (elevation above the still level; NaN samples are dropped).

    An up-crossing is a passage from below ``-band_m`` to above ``+band_m``; a record that starts within the band
    (water at rest) counts its start as one, so a leading crest from still water is a wave.  A wave is the part
    between two up-crossings (or the last one and the end, when the elevation has gone below ``-band_m`` after its
    crest); its crest is the highest sample, its trough the lowest after the crest."""
    t = np.asarray(time_s, dtype=float)
    eta = np.asarray(eta_m, dtype=float)
    ok = np.isfinite(t) & np.isfinite(eta)
    t, eta = t[ok], eta[ok]
    if eta.size < 2:
        return []
    state = np.zeros(eta.size, dtype=np.int8)
    state[eta > band_m] = 1
    state[eta < -band_m] = -1
    # the record's start within the band is the still water before the first wave: treat it as below
    last = -1 if state[0] == 0 else int(state[0])
    starts = [0] if state[0] == 0 else []
    for k in range(1, eta.size):
        if state[k] == 0:
            continue
        if state[k] == 1 and last == -1:
            j = k - 1  # the wave starts at the last sample at or below the level before it rises through the band
            while j > 0 and eta[j] > 0.0:
                j -= 1
            starts.append(j)
        last = int(state[k])
    starts = sorted(set(starts))
    waves = []
    for n, a in enumerate(starts):
        b = starts[n + 1] if n + 1 < len(starts) else eta.size
        seg = eta[a:b]
        if not (seg > band_m).any() or not (seg < -band_m).any():
            continue  # no crest, or the record ends before its trough
        i_crest = a + int(np.argmax(seg))
        after = eta[i_crest:b]
        if not (after < -band_m).any():
            continue  # the lowest part came before the crest: no trough follows it in this wave
        i_trough = i_crest + int(np.argmin(after))
        # the trough is over once the elevation has come back up into the band after it
        complete = n + 1 < len(starts) or bool((eta[i_trough:b] >= -band_m).any())
        waves.append(Wave(crest_m=float(eta[i_crest]), crest_time_s=float(t[i_crest]), trough_m=float(eta[i_trough]),
                          trough_time_s=float(t[i_trough]), complete=complete))
    return waves


def highest_wave(time_s, eta_m, spacing_m: float = 0.0) -> dict:
    """The highest one-wave height of a gauge record, with its crest and trough (values and times), the band
    used, and the record's elevation range (its maximum minus its minimum, which may span two waves).  Heights
    are None where the record holds no crest followed by a trough."""
    eta = np.asarray(eta_m, dtype=float)
    finite = eta[np.isfinite(eta)]
    out = {"height_m": None, "crest_m": None, "crest_time_s": None, "trough_m": None, "trough_time_s": None,
           "complete": None, "n_waves": 0, "band_m": None,
           "elevation_range_m": float(finite.max() - finite.min()) if finite.size else None}
    if finite.size < 2:
        return out
    band = hysteresis_band(finite, spacing_m)
    waves = zero_upcrossing_waves(time_s, eta, band)
    out.update(n_waves=len(waves), band_m=band)
    if not waves:
        return out
    best = max(waves, key=lambda w: w.height_m)
    out.update(height_m=best.height_m, crest_m=best.crest_m, crest_time_s=best.crest_time_s, trough_m=best.trough_m,
               trough_time_s=best.trough_time_s, complete=best.complete)
    return out



def headline_wave_over_slide(summary: dict) -> bool:
    """Whether a run's largest wave height (``max_wave_height_gauge``) is at a gauge the slide passes under
    (``wave_gauges_over_slide``): its crest and trough are then the slide's passage, not a travelling wave, and
    ``max_wave_height_beyond_slide_m`` is the travelling waves' highest."""
    gauge = summary.get("max_wave_height_gauge")
    return bool(gauge) and gauge in (summary.get("wave_gauges_over_slide") or [])
