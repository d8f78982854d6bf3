"""The case report's provenance page: what ran (version, revision, machine, scene hash) and the result folder's
files with their sizes."""
from __future__ import annotations

import datetime as _dt
from pathlib import Path


from landsurge.reports.pages import _get, _row_heights, _table, fmt


def _folder_listing(folder: Path, skip=()):
    rows = []
    for p in sorted(folder.iterdir()):
        if p.name.startswith(".") or p.name in skip:
            continue
        if p.is_dir():
            files = [f for f in p.rglob("*") if f.is_file()]
            rows.append([p.name + "/", f"{len(files)} file{'' if len(files) == 1 else 's'}",
                         _size(sum(f.stat().st_size for f in files))])
        else:
            rows.append([p.name, _dt.datetime.fromtimestamp(p.stat().st_mtime).strftime("%Y-%m-%d %H:%M"),
                         _size(p.stat().st_size)])
    return rows


def _size(n):
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1000.0
    return str(n)


def _in_groups(token: str, group: int = 32) -> str:
    """A long unbroken token (a hash) in lines of ``group`` characters, so that it stays inside its table cell
    (a hex digit is wider than the average character the table's wrapping assumes)."""
    if " " in token or len(token) <= group:
        return token
    return "\n".join(token[k:k + group] for k in range(0, len(token), group))


def _provenance_page(case, made_files):
    def draw(fig):
        s = case.summary
        finished = s.get("finished_at") or (_dt.datetime.fromtimestamp((case.dir / "summary.json").stat().st_mtime)
                                            .isoformat(timespec="seconds") + " (summary.json written)")
        rows = [["landsurge version", str(s.get("landsurge_version", "n/a"))],
                ["git revision", str(s.get("git_revision") or "not recorded")],
                ["scene hash (SHA-256)", _in_groups(str(s.get("scene_hash", "n/a")))],
                ["run finished", str(finished)],
                ["report built", _dt.datetime.now().isoformat(timespec="seconds")],
                ["machine", str(s.get("machine", "n/a"))],
                ["run time / compile time",
                 f"{fmt(_get(s, 'run_time_s'), 's')} / {fmt(_get(s, 'compile_time_s'), 's')}"],
                ["time steps / simulated time", f"{s.get('n_steps', 'n/a')} / {fmt(_get(s, 'simulated_time_s'), 's')}"],
                ["throughput", fmt(_get(s, "particle_steps_per_s"), "particle steps per s")],
                ["result folder", str(case.dir.resolve())]]
        if s.get("fidelity") == "screening":   # no SPH run: say what ran instead of zero steps
            rows = [r for r in rows if r[0] not in ("time steps / simulated time", "throughput")]
            rows[[r[0] for r in rows].index("run time / compile time")] = [
                "run", f"{s.get('method') or 'the empirical screening only (no SPH run)'}, "
                       f"{fmt(_get(s, 'run_time_s'), 's')}"]
        fig.text(0.05, 0.895, "Run", fontsize=11, weight="bold", va="top")
        y_run = _table(fig, 0.05, 0.87, [0.13, 0.33], ["Item", "Value"], rows, fontsize=8.5)
        listing = _folder_listing(case.dir, skip=("report.pdf",))
        listing += [[p, "this report", ""] for p in made_files if p not in [r[0] for r in listing]]
        fig.text(0.53, 0.895, "Files in the result folder", fontsize=11, weight="bold", va="top")
        widths = [0.22, 0.14, 0.08]
        heights, _ = _row_heights([["File", "", ""]] + listing, widths, 7.5)
        slots = [(0.53, 0.87), (0.05, y_run - 0.045)]
        k = 0
        for n_slot, (x0, y0) in enumerate(slots):
            used, stop = heights[0], k
            last = n_slot == len(slots) - 1
            while stop < len(listing) and y0 - used - heights[stop + 1] > 0.07 + (0.03 if last else 0.0):
                used += heights[stop + 1]
                stop += 1
            if stop == k:
                break
            shown = listing[k:stop]
            if last and stop < len(listing):
                shown = shown + [[f"... and {len(listing) - stop} more", "", ""]]
            if n_slot > 0:
                fig.text(x0, y0 + 0.025, "Files in the result folder (continued)", fontsize=11, weight="bold",
                         va="top")
            _table(fig, x0, y0, widths, ["File", "Modified", "Size"], shown, fontsize=7.5,
                   aligns=["left", "left", "right"])
            k = stop
            if k >= len(listing):
                break
    return draw
