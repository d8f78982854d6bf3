"""How many threads a run's compiled loops use: the CPUs this process may use, shared fairly with the other
landsurge runs on the machine.

numba's parallel loops end in a barrier: every thread of the team must finish its share before the step goes
on.  When two processes each run as many threads as the machine has cores, a barrier often waits for a thread
the operating system has descheduled in favour of the other process (and OpenMP's waiting threads spin,
taking the core from the thread that is late), so each of the thousands of parallel regions a run takes per
second can wait a scheduler time slice: the runs slow down far more than the sharing explains
(docs/performance.md gives the measurements).  The cure is not to oversubscribe: each run registers itself
in a folder shared by the landsurge processes of this user (:class:`ActiveRuns`), and every
REBALANCE_INTERVAL_S of wall time a run sets its threads to its share of the usable CPUs (:class:`ThreadShare`),
so two runs on 2 cores run one thread each, and a run left alone takes both again.

The usable CPUs are the fewest of the machine's CPUs, this process's affinity mask and its cgroup's CPU quota
(a container limited to 2 CPUs on a 64-core host sees 64 in ``os.cpu_count()``).
"""
from __future__ import annotations

import math
import os
import tempfile
import time
from pathlib import Path

# how often (wall seconds) a run recounts the landsurge runs on the machine and resets its threads
REBALANCE_INTERVAL_S = 2.0
# the environment variable that fixes the threads of every run of a process (set by --threads)
THREADS_ENV = "LANDSURGE_THREADS"
# the folder where running landsurge processes register (default: one per user under the temporary folder)
ACTIVE_RUNS_ENV = "LANDSURGE_ACTIVE_RUNS_DIR"


def cgroup_cpu_quota(root: Path = Path("/sys/fs/cgroup"), proc_cgroup: Path = Path("/proc/self/cgroup")) -> float | None:
    """CPUs this process's cgroup may use (quota / period), the smallest along its cgroup's path; None when
    there is no limit or no cgroup file to read.  cgroup v2 (``cpu.max``: "quota period" or "max period") and
    v1 (``cpu.cfs_quota_us`` / ``cpu.cfs_period_us``, quota -1 for none)."""
    limits = []
    try:
        lines = proc_cgroup.read_text().splitlines()
    except OSError:
        lines = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, rel = parts
        rel = rel.lstrip("/")
        if controllers == "":  # v2: walk from the process's cgroup up to the root
            path = root / rel
            while True:
                limits.append(_v2_limit(path / "cpu.max"))
                if path == root or root not in path.parents:
                    break
                path = path.parent
        elif "cpu" in controllers.split(","):
            for base in (root / controllers, root / "cpu", root / "cpu,cpuacct"):
                for folder in (base / rel, base):
                    limits.append(_v1_limit(folder))
    limits = [v for v in limits if v is not None]
    return min(limits) if limits else None


def _v2_limit(path: Path) -> float | None:
    try:
        quota, period = path.read_text().split()[:2]
    except (OSError, ValueError):
        return None
    if quota == "max":
        return None
    try:
        return int(quota) / int(period)
    except (ValueError, ZeroDivisionError):
        return None


def _v1_limit(folder: Path) -> float | None:
    try:
        quota = int((folder / "cpu.cfs_quota_us").read_text())
        period = int((folder / "cpu.cfs_period_us").read_text())
    except (OSError, ValueError):
        return None
    return quota / period if quota > 0 and period > 0 else None


def usable_cpus() -> int:
    """The CPUs this process may use: the fewest of os.cpu_count(), its affinity mask and its cgroup quota
    (rounded down, at least 1)."""
    n = os.cpu_count() or 1
    try:
        n = min(n, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        pass
    quota = cgroup_cpu_quota()
    if quota is not None:
        n = min(n, max(1, math.floor(quota + 1e-9)))
    return max(1, n)


def fair_threads(usable: int, active_runs: int, most: int) -> int:
    """Threads of one of ``active_runs`` runs sharing ``usable`` CPUs: an equal share, at least 1, at most
    ``most`` (numba's pool)."""
    return max(1, min(most, usable // max(1, active_runs)))


def requested_threads() -> int | None:
    """The threads fixed for this process's runs (``--threads``, through LANDSURGE_THREADS), or None."""
    value = os.environ.get(THREADS_ENV)
    if not value:
        return None
    try:
        n = int(value)
    except ValueError:
        raise ValueError(f"{THREADS_ENV}={value!r}: expected a whole number of threads >= 1") from None
    if n < 1:
        raise ValueError(f"{THREADS_ENV}={value!r}: expected a whole number of threads >= 1")
    return n


def _start_time(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (/proc/PID/stat, field 22), or None where /proc is not
    readable: with the pid it names one process, also after the pid is reused."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat[stat.rindex(")") + 2:].split()[19]


class ActiveRuns:
    """The landsurge runs going on on this machine: one file per running process, named by its pid and holding
    its start time, in a folder of this user's; files of processes that have ended (or whose pid another process
    now has) are not counted, and are removed."""

    def __init__(self, folder: Path | None = None):
        default = Path(tempfile.gettempdir()) / f"landsurge-active-runs-{os.getuid() if hasattr(os, 'getuid') else 0}"
        self.folder = Path(folder or os.environ.get(ACTIVE_RUNS_ENV) or default)
        self.mine: Path | None = None

    def register(self) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self.mine = self.folder / str(os.getpid())
            self.mine.write_text(_start_time(os.getpid()) or "")
        except OSError:
            self.mine = None  # a read-only temporary folder: the run counts itself alone

    def unregister(self) -> None:
        if self.mine is not None:
            try:
                self.mine.unlink()
            except OSError:
                pass
            self.mine = None

    def count(self) -> int:
        """Running landsurge processes, this one included."""
        n = 0
        try:
            entries = list(self.folder.iterdir())
        except OSError:
            return 1
        for entry in entries:
            try:
                pid = int(entry.name)
            except ValueError:
                continue
            if pid == os.getpid() or _alive(pid, entry):
                n += 1
            else:
                try:
                    entry.unlink()
                except OSError:
                    pass
        return n if self.mine is not None else n + 1  # unregistered: itself besides the others


def _alive(pid: int, entry: Path | None = None) -> bool:
    """Whether the process that wrote ``entry`` still runs: its pid exists and, where both are known, has the
    start time the file holds."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    except OSError:
        return False
    if entry is not None:
        try:
            recorded = entry.read_text().strip()
        except OSError:
            recorded = ""
        now = _start_time(pid)
        if recorded and now is not None and recorded != now:
            return False
    return True


class ThreadShare:
    """A run's threads while it runs: fixed by ``--threads`` (LANDSURGE_THREADS), else its fair share of the
    usable CPUs among the landsurge runs registered on the machine, recounted every REBALANCE_INTERVAL_S.
    Records the fewest and most threads it ran with and the most runs it shared the machine with; restores
    numba's thread count when it ends."""

    def __init__(self, registry: ActiveRuns | None = None, requested: int | None = None):
        self.registry = registry if registry is not None else ActiveRuns()
        self.requested = requested if requested is not None else requested_threads()
        self.usable = usable_cpus()
        self.threads_min = None
        self.threads_max = None
        self.runs_max = 1
        self._next_check = 0.0
        self._saved = None
        self._thread_seconds = {}
        self._since = None

    def __enter__(self):
        import numba

        self._saved = numba.get_num_threads()
        self.registry.register()
        self.update(force=True)
        return self

    def __exit__(self, *exc):
        import numba

        self._close_interval()
        self.registry.unregister()
        if self._saved is not None:
            numba.set_num_threads(self._saved)
        return False

    def update(self, force: bool = False) -> int:
        """Reset the threads if REBALANCE_INTERVAL_S has passed since the last check (or ``force``)."""
        import numba

        now = time.monotonic()
        if not force and now < self._next_check:
            return numba.get_num_threads()
        self._next_check = now + REBALANCE_INTERVAL_S
        most = int(numba.config.NUMBA_NUM_THREADS)
        if self.requested is not None:
            n = max(1, min(self.requested, most))
        else:
            runs = self.registry.count()
            self.runs_max = max(self.runs_max, runs)
            n = fair_threads(self.usable, runs, most)
        if n != numba.get_num_threads() or self._since is None:
            self._close_interval()
            numba.set_num_threads(n)
            self._since = now
        self.threads_min = n if self.threads_min is None else min(self.threads_min, n)
        self.threads_max = n if self.threads_max is None else max(self.threads_max, n)
        return n

    def _close_interval(self) -> None:
        import numba

        if self._since is not None:
            n = numba.get_num_threads()
            self._thread_seconds[n] = self._thread_seconds.get(n, 0.0) + time.monotonic() - self._since
            self._since = time.monotonic()

    def summary(self) -> dict:
        """Summary keys: the threads most of the run's wall time used, the fewest and most, and the runs it shared
        the machine with at most."""
        self._close_interval()
        main = max(self._thread_seconds, key=self._thread_seconds.get) if self._thread_seconds else self.threads_max
        return {"threads": main, "threads_min": self.threads_min, "threads_max": self.threads_max,
                "threads_fixed": self.requested is not None, "usable_cpus": self.usable,
                "concurrent_runs_max": self.runs_max}
