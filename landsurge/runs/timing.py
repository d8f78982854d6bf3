"""Wall time of a run's stages, so that a user's clock and the benchmark agree on where the time goes.

A :class:`StageClock` adds up the wall time spent in named stages (``with clock.stage("outputs"): ...``),
with the number of times each was entered.  A run carries one from its set-up (particle build, load table) through
its loop (compilation, the SPH steps, the slide's coupling, the per-step checks, each output callback) to its
result files; ``landsurge bench --answer`` adds the plots, the report and the animation.
"""
from __future__ import annotations

import time
from contextlib import contextmanager, nullcontext


class StageClock:
    """Seconds and entries per named stage, in the order the stages were first entered."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    @contextmanager
    def stage(self, name: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            self.add(name, time.perf_counter() - start)

    def add(self, name: str, seconds: float, calls: int = 1) -> None:
        self.seconds[name] = self.seconds.get(name, 0.0) + float(seconds)
        self.calls[name] = self.calls.get(name, 0) + int(calls)

    def merge(self, other: "StageClock") -> None:
        for name, seconds in other.seconds.items():
            self.add(name, seconds, other.calls.get(name, 0))

    def total(self) -> float:
        return sum(self.seconds.values())

    def as_dict(self) -> dict:
        """{stage: seconds}, for summary.json."""
        return {name: float(s) for name, s in self.seconds.items()}


def stage(clock: StageClock | None, name: str):
    """``clock.stage(name)``, or a context that times nothing when there is no clock."""
    return clock.stage(name) if clock is not None else nullcontext()
