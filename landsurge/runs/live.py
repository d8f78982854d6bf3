"""Watching a run while it goes: ``landsurge run SCENE --live``.

A :class:`LiveView` is called by the simulation at every output time.  It redraws the particles (fluid
coloured by speed, the slide, the ground) and the probe or gauge curves recorded so far, either in a
matplotlib window (when a display and an interactive backend are available) or, headless, into
``live.png`` in the result folder, rewritten atomically so that an image viewer never reads half a file.

The view throttles itself so that it cannot slow the run by more than ``max_share`` (default 5 %): after
a redraw that took r seconds it waits at least max(every_s, r / max_share) of wall time before the next.
The simulation adds the view's own time to the summary (live_time_s), so the cost is measured, not assumed.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from landsurge.output.files import atomic_path
from landsurge.sph import layout as L

# at most this many fluid particles are drawn (a random but fixed subset beyond it)
MAX_DRAWN = 40_000


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class LiveView:
    def __init__(self, out_dir, *, every_s: float = 3.0, max_share: float = 0.05, window: bool | None = None):
        self.out_png = Path(out_dir) / "live.png"
        self.every_s = float(every_s)
        self.max_share = float(max_share)
        self.window = display_available() if window is None else bool(window)
        self._next = 0.0
        self._fig = None
        self.redraws = 0
        self.render_time_s = 0.0

    def update(self, sim, columns) -> None:
        """Redraw if the throttle allows; the time taken is added to ``render_time_s`` (the run reports it as
        live_time_s)."""
        now = time.perf_counter()
        if now < self._next:
            return
        self.draw(sim, columns)
        took = time.perf_counter() - now
        self.redraws += 1
        self.render_time_s += took
        self._next = time.perf_counter() + max(self.every_s, took / self.max_share)

    def close(self, sim, columns) -> None:
        """Draw the final state once (so live.png shows the end of the run); counted in ``render_time_s``."""
        start = time.perf_counter()
        self.draw(sim, columns)
        self.render_time_s += time.perf_counter() - start

    # ------------------------------------------------------------------ drawing
    def _figure(self):
        if self._fig is not None:
            return self._fig
        if self.window:
            import matplotlib.pyplot as plt

            plt.ion()
            fig = plt.figure(figsize=(10.0, 6.0))
        else:
            fig = Figure(figsize=(10.0, 6.0))
            FigureCanvasAgg(fig)
        self._fig = fig
        return fig

    def draw(self, sim, columns) -> None:
        s = sim.solver
        f = s.fields
        fig = self._figure()
        fig.clear()
        ax = fig.add_subplot(2, 1, 1)
        fluid = np.flatnonzero(s.kind == L.FLUID)
        if fluid.size > MAX_DRAWN:
            fluid = fluid[:: int(np.ceil(fluid.size / MAX_DRAWN))]
        wall = s.kind == L.WALL
        ground = wall & (s.body == 0)
        slide = wall & (s.body > 0)
        size = max(0.3, min(6.0, 4000.0 / max(fluid.size, 1)))
        ax.scatter(f[L.F_X, ground], f[L.F_Y, ground], s=size, c="#9a9a9a", lw=0, rasterized=True)
        if slide.any():
            ax.scatter(f[L.F_X, slide], f[L.F_Y, slide], s=size, c="#8c510a", lw=0, rasterized=True)
        speed = np.hypot(f[L.F_VX, fluid], f[L.F_VY, fluid])
        sc = ax.scatter(f[L.F_X, fluid], f[L.F_Y, fluid], s=size, c=speed, cmap="viridis", lw=0, rasterized=True)
        fig.colorbar(sc, ax=ax, label="speed (m/s)", shrink=0.85)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        title = f"{sim.scene.name}: t = {s.time_s:.3f} s of {sim.scene.time.t_end_s:g} s, step {s.n_steps}"
        model = getattr(sim, "model", None)
        if model is not None and getattr(model, "body", None) is not None:
            d = model.dynamics
            title += f"; slide v = {d.speed_mps:.3g} m/s"
        ax.set_title(title, fontsize=10)
        ax2 = fig.add_subplot(2, 1, 2)
        t = np.asarray(columns.get("time_s", []), dtype=float)
        for name, values in columns.items():
            if name == "time_s" or len(values) != len(t):
                continue
            ax2.plot(t, np.asarray(values, dtype=float), lw=1.0, label=name)
        ax2.set_xlim(0.0, sim.scene.time.t_end_s)
        ax2.set_xlabel("time t (s)")
        units = {name.rsplit("_", 1)[-1] for name in columns if name != "time_s" and "_" in name}
        ax2.set_ylabel({"m": "elevation above still water (m)", "Pa": "pressure (Pa)"}.get(
            units.pop() if len(units) == 1 else "", "probe value (unit in the name)"))
        ax2.grid(alpha=0.3)
        if len(columns) > 1:
            ax2.legend(fontsize=7, ncol=4, loc="upper left")
        fig.tight_layout()
        if self.window:
            import matplotlib.pyplot as plt

            fig.canvas.draw_idle()
            plt.pause(0.001)
        else:
            with atomic_path(self.out_png) as tmp:
                fig.savefig(tmp, dpi=90, format="png")
