import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUDIES = ROOT / "studies"
sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("MPLBACKEND", "Agg")
# one numba thread per test process (set before numba is imported; batch workers inherit it): on a 2-core machine
# that another job shares, a two-thread parallel loop waits at every step for a descheduled thread, so a test's
# cost follows its step count and can grow thirtyfold; alone, one thread costs about a fifth more
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
