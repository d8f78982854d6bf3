"""The figures of a case report drawn from its result files: the gauges' records, the maximum-elevation envelope,
the surface in x and t, and the run's diagnostics page."""
from __future__ import annotations


import matplotlib
import matplotlib.ticker
import numpy as np

from landsurge.reports.landslide_plots import _draw_valley, _ground
from landsurge.reports.pages import DENSITY_ERROR_BULK_LIMIT, DENSITY_ERROR_LIMIT, _get, _paragraphs, _pct, fmt
from landsurge.reports.panels import _valley_limits


def density_error_detail(s) -> str:
    """Where, when and how the largest density error arose, and the bulk error beside it: 'compression at
    t = 0.76 s, x = 1.2 m, y = 0.4 m; 99 % of the water within 0.3 % at every output' ('' when not recorded)."""
    parts = []
    kind, when = s.get("max_density_error_kind"), _get(s, "max_density_error_time_s")
    if kind is not None and when is not None:
        parts.append(f"{kind} at t = {fmt(when, 's')}, x = {fmt(_get(s, 'max_density_error_x_m'), 'm')}, "
                     f"y = {fmt(_get(s, 'max_density_error_y_m'), 'm')}")
    p99 = _get(s, "density_error_p99_max")
    if p99 is not None:
        parts.append(f"99 % of the water within {_pct(p99)} at every output")
    return "; ".join(parts)


def _bracketed(text: str) -> str:
    return f" ({text})" if text else ""


def _draw_gauges(case):
    ts = case.csv("timeseries.csv")
    s = case.summary
    gauges = [c for c in ts.columns if c.endswith("_m") and c != "runup_m"]
    heights = s.get("wave_height_by_gauge_m") or {}
    xs = {g.name: g.x_m for g in case.scene.gauges}

    def draw(c):
        n = int(bool(gauges)) + int("runup_m" in ts)
        gs = c.add_gridspec(n, 1, left=0.08, right=0.98, bottom=0.08, top=0.96, hspace=0.28)
        r = 0
        t = ts["time_s"].to_numpy()
        if gauges:
            ax = c.add_subplot(gs[r])
            r += 1
            for col in gauges:
                name = col[:-2]
                label = name + (f" (x = {fmt(xs[name], 'm')})" if name in xs else "")
                if heights.get(name) is not None:
                    label += f", wave height {fmt(heights[name], 'm')}"
                ax.plot(t, ts[col], lw=1.2, label=label)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylabel("surface elevation above still water (m)")
            ax.set_title("Wave gauges", fontsize=10, loc="left")
            ax.legend(loc="upper left", fontsize=8)
            ax.grid(alpha=0.3)
            ax.set_xlim(t[0], t[-1])
        if "runup_m" in ts:
            ax = c.add_subplot(gs[r])
            ax.plot(t, ts["runup_m"], color="tab:red", lw=1.3)
            rmax, tr = _get(s, "max_runup_m"), _get(s, "time_of_max_runup_s")
            if rmax is not None and tr is not None:
                # named in the legend: a note beside the mark ran over the curve
                ax.plot(tr, rmax, "v", color="k", ls="none", clip_on=False,
                        label=f"max run-up {fmt(rmax, 'm')} at t = {fmt(tr, 's')}")
                ax.legend(loc="upper left", fontsize=8, framealpha=1.0)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylabel("run-up above still water (m)")
            ax.set_title("Run-up on the far bank", fontsize=10, loc="left")
            ax.grid(alpha=0.3)
            ax.set_xlim(t[0], t[-1])
        c.axes[-1].set_xlabel("time t (s)")
    return draw


def _draw_envelope(case):
    env = case.csv("envelope.csv")
    sc = case.scene

    def draw(c):
        gs = c.add_gridspec(2, 1, left=0.08, right=0.93, bottom=0.08, top=0.95, hspace=0.35, height_ratios=[1, 1])
        ax = c.add_subplot(gs[0])
        _, gx, gz = _ground(sc)
        _draw_valley(ax, sc, gx, gz)
        level = sc.valley.water_level_m
        x, e = env["x_m"].to_numpy(), env["max_elevation_m"].to_numpy()
        ax.plot(x, level + e, color="tab:red", lw=1.3, label="highest water surface over the run")
        for g in sc.gauges:
            ax.axvline(g.x_m, color="#777777", lw=0.6, ls=":")
        xl, zl = _valley_limits(sc, level + e)
        ax.set_xlim(*xl)
        ax.set_ylim(*zl)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.legend(loc="lower left", fontsize=8)
        ax.set_title("Maximum water surface, to scale", fontsize=10, loc="left")
        ax2 = c.add_subplot(gs[1])
        ax2.plot(x, e, color="tab:red", lw=1.3, label="maximum elevation above still water")
        k = int(np.nanargmax(e))
        # the peak named in the legend: a note beside the mark ran off the page or over the legend
        ax2.plot(x[k], e[k], "v", color="k", ls="none", clip_on=False,
                 label=f"its peak: {fmt(e[k], 'm')} at x = {fmt(x[k], 'm')}, "
                       f"t = {fmt(env['time_of_max_s'].iloc[k], 's')}")
        for g in sc.gauges:
            ax2.axvline(g.x_m, color="#777777", lw=0.6, ls=":")
            ax2.text(g.x_m, 1.0, g.name, transform=ax2.get_xaxis_transform(), fontsize=8, ha="center",
                     va="bottom", color="#555555")
        ax2.set_xlabel("x (m)")
        ax2.set_ylabel("maximum elevation (m)")
        ax2.grid(alpha=0.3)
        ax3 = ax2.twinx()
        ax3.plot(x, env["time_of_max_s"], ".", color="#777777", ms=3, label="time of the maximum")
        ax3.set_ylabel("time of the maximum (s)", color="#555555")
        h1, l1 = ax2.get_legend_handles_labels()
        h2, l2 = ax3.get_legend_handles_labels()
        ax3.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8, framealpha=1.0)  # on the twin: over its dots
        ax2.set_xlim(*xl)
    return draw


def _draw_surface_xt(case, surf):
    sc = case.scene

    def draw(c):
        gs = c.add_gridspec(1, 2, width_ratios=[1, 0.02], left=0.08, right=0.93, bottom=0.09, top=0.92, wspace=0.03)
        ax = c.add_subplot(gs[0])
        eta = np.asarray(surf["z_m"], dtype=float) - float(surf["level_m"])
        lim = float(np.nanmax(np.abs(eta))) if np.isfinite(eta).any() else 1.0
        im = ax.pcolormesh(surf["x_m"], surf["time_s"], np.ma.masked_invalid(eta), cmap="RdBu_r", vmin=-lim,
                           vmax=lim, shading="nearest", rasterized=True)
        for g in sc.gauges:
            ax.axvline(g.x_m, color="k", lw=0.6, ls=":")
            ax.text(g.x_m, 1.0, g.name, transform=ax.get_xaxis_transform(), fontsize=8, ha="center", va="bottom")
        ax.set_facecolor("#d9cdb6")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("time t (s)")
        # the title above the gauge names, which stand on the top of the axes
        ax.set_title("Surface elevation above still water along the valley (beige: dry or outside the water)",
                     fontsize=10, loc="left", pad=14)
        c.colorbar(im, cax=c.add_subplot(gs[1]), label="surface elevation above still water (m)")
    return draw


def _draw_diagnostics(diag, summary):
    def draw(c):
        gs = c.add_gridspec(2, 2, left=0.08, right=0.98, bottom=0.08, top=0.95, hspace=0.3, wspace=0.22)
        t = diag["time_s"].to_numpy()
        d = diag.iloc[1:] if len(diag) > 1 and diag["dt_s"].iloc[0] == 0 else diag
        ax = c.add_subplot(gs[0, 0])
        ax.plot(d["time_s"], d["dt_s"] * 1e3, lw=1.0)
        ax.set_ylabel("time step dt (ms)")
        ax.set_title("Time step", fontsize=10, loc="left")
        ax = c.add_subplot(gs[0, 1])
        ax.step(t, diag["fluid_particles_removed"], where="post", color="tab:orange", lw=1.2)
        ax.set_ylabel("water particles removed")
        ax.set_title("Particles removed (left the domain)", fontsize=10, loc="left")
        removed = float(diag["fluid_particles_removed"].max())
        ax.set_ylim(bottom=-0.5, top=max(1.0, removed * 1.1 + 0.5))
        ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        if removed == 0:
            ax.text(0.5, 0.6, "no water particle left the domain", transform=ax.transAxes, ha="center",
                    fontsize=9, color="#555555")
        ax = c.add_subplot(gs[1, 0])
        ax.plot(t, diag["max_density_error"] * 100.0, color="tab:green", lw=1.0, label="largest")
        if "density_error_p99" in diag:
            ax.plot(t, diag["density_error_p99"] * 100.0, color="tab:olive", lw=1.0, ls=":",
                    label="99 % of the water within")
        ax.axhline(DENSITY_ERROR_LIMIT * 100.0, color="tab:red", ls="--", lw=0.8,
                   label=f"{_pct(DENSITY_ERROR_LIMIT, 1)} (largest)")
        ax.axhline(DENSITY_ERROR_BULK_LIMIT * 100.0, color="tab:orange", ls="--", lw=0.8,
                   label=f"{_pct(DENSITY_ERROR_BULK_LIMIT, 1)} (99 %)")
        ax.set_ylabel("|ρ/ρ0 − 1| (%)")
        ax.set_title("Density error", fontsize=10, loc="left")
        ax.legend(loc="upper left")
        ax = c.add_subplot(gs[1, 1])
        ax.plot(t, diag["energy_J_per_m"] / 1e6 if diag["energy_J_per_m"].abs().max() > 1e6
                else diag["energy_J_per_m"], color="tab:purple", lw=1.0)
        ax.set_ylabel("energy (MJ per m width)" if diag["energy_J_per_m"].abs().max() > 1e6
                      else "energy (J per m width)")
        ax.set_title("Total energy of the water", fontsize=10, loc="left")
        for ax in c.axes:
            ax.grid(alpha=0.3)
            ax.set_xlabel("time t (s)")
            ax.set_xlim(t[0], t[-1])
    return draw


def _diagnostics_page(case, graphics, diag):
    def draw(fig):
        s = case.summary
        line = (f"{s.get('n_steps', 'n/a')} steps, dt {fmt(_get(s, 'dt_min_s'), 's')} to "
                f"{fmt(_get(s, 'dt_max_s'), 's')}; maximum density error {_pct(_get(s, 'max_density_error'))}"
                f"{_bracketed(density_error_detail(s))}; "
                f"energy rise {_pct(_get(s, 'energy_rise'))}; water particles removed "
                f"{s.get('fluid_particles_removed', 'n/a')}")
        if _get(s, "slide_energy_budget_error") is not None:
            line += f"; slide energy budget error {fmt(_get(s, 'slide_energy_budget_error'))}"
        _paragraphs(fig, 0.05, 0.905, [line + "."], fontsize=9, width=0.92)
        graphics.place(fig, (0.05, 0.075, 0.97, 0.855), _draw_diagnostics(diag, s), "diagnostics.png")
    return draw
