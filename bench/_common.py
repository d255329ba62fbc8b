"""Helpers shared by the benchmark scripts of ``bench/``.

Nothing here is part of the pmcdt package: these are the pieces every benchmark needs to report
honestly (which machine, how loaded, which versions, which command) and to measure peak memory
the same way, plus the code that rewrites one marked section of ``docs/benchmarks.md`` and
leaves the sections of other benchmarks alone.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import re
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path

#: Repository root (the parent of ``bench/``).
ROOT = Path(__file__).resolve().parents[1]
#: The maps: ``../shared/data`` when it stands beside the repository, else the repository's
#: own copy of the same maps in ``tests/data``.
DATA = next((d for d in (ROOT.parent / "shared" / "data", ROOT / "tests" / "data") if d.is_dir()),
            ROOT / "tests" / "data")
#: The document that every benchmark writes its marked section into.
DOC = ROOT / "docs" / "benchmarks.md"

DOC_INTRO = """\
# Benchmarks

Figures measured by the scripts in `bench/` (see `bench/README.md` for how to run them and what
every column means). Each section below is generated between its `<!-- NAME:begin -->` and
`<!-- NAME:end -->` markers by its script and rewritten whole on every run; edit the scripts, not
the tables. Every section records the machine, its load, the library versions and the exact
command, so a figure can be reproduced and judged.
"""

# ---------------------------------------------------------------------------------------------
# Memory: peak resident set size of the current process (Linux /proc).


def proc_status_kib(field: str) -> int | None:
    """Value of one ``/proc/self/status`` field in KiB (``VmRSS``, ``VmHWM``), or None."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def reset_peak_rss() -> bool:
    """Reset the kernel's high-water mark of RSS to the current RSS (Linux >= 4.0).

    Writing ``5`` to ``/proc/self/clear_refs`` makes ``VmHWM`` equal to ``VmRSS``, so the peak
    measured after a call is the peak *of that call*, not of the imports and input loading done
    before it.  Returns False when the kernel or sandbox refuses it; the caller then falls back
    to ``VmHWM`` without a reset, which is only an upper bound of the call's own peak.
    """
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


class PeakMeter:
    """Measure the peak RSS increase of a block of code, in bytes.

    ``increase = VmHWM after - VmRSS before``, with ``VmHWM`` reset to ``VmRSS`` just before
    (see `reset_peak_rss`).  Without ``/proc`` it falls back to ``ru_maxrss``, which cannot be
    reset, so the figure is the process's peak minus the RSS before: valid only in a fresh
    process whose earlier peak was lower.
    """

    def __enter__(self) -> PeakMeter:
        self.reset_ok = reset_peak_rss()
        self.rss_before = proc_status_kib("VmRSS")
        if self.rss_before is None:
            import resource

            self.rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return self

    def __exit__(self, *exc: object) -> None:
        hwm = proc_status_kib("VmHWM")
        if hwm is None:
            import resource

            hwm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        self.peak_increase = max(0, hwm - self.rss_before) * 1024
        self.method = "VmHWM reset" if self.reset_ok else "VmHWM (no reset)"


# ---------------------------------------------------------------------------------------------
# Machine and environment.


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cores() -> str:
    logical = os.cpu_count() or 0
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = logical
    return f"{logical} logical CPUs ({usable} usable by this process)"


def total_memory() -> str:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return f"{int(line.split()[1]) / 2**20:.1f} GiB"
    except OSError:
        pass
    return "unknown"


def load_average() -> tuple[float, float, float]:
    try:
        return os.getloadavg()
    except OSError:
        return (float("nan"),) * 3


def package_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def git_revision() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=ROOT, capture_output=True, text=True, check=True).stdout
        return rev + (" (with uncommitted changes)" if dirty.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def command_line() -> str:
    """The command as it was typed, relative to the repository root when possible."""
    argv = list(sys.argv)
    try:
        argv[0] = str(Path(argv[0]).resolve().relative_to(ROOT))
    except ValueError:
        pass
    return "python " + " ".join(shlex.quote(a) for a in argv)


def utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def shared_machine_note(peak_load: float) -> str:
    """A warning paragraph when other processes competed with the benchmark for the CPUs.

    The benchmark keeps about one core busy itself, so the machine counts as shared once the
    1-minute load average exceeds that by more than half a core.
    """
    n = os.cpu_count() or 1
    if peak_load > 1.5:
        return (f"**Shared-machine run:** the 1-minute load average reached {peak_load:.2f} on "
                f"{n} CPUs while the benchmark itself keeps about one busy, so other processes "
                "competed for the cores, the memory bandwidth and the caches. Absolute times are "
                "inflated and noisy, and since the libraries ran one after another under a "
                "varying load, so are the ratios; *min s* is the least disturbed figure.")
    return ""


# ---------------------------------------------------------------------------------------------
# The document.


def replace_section(text: str, name: str, body: str) -> str:
    """Return `text` with the section between ``<!-- name:begin/end -->`` set to `body`.

    The section is appended at the end when the markers are absent; everything outside the
    markers is kept byte for byte.
    """
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    block = f"{begin}\n{body.rstrip()}\n{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.DOTALL)
    if pattern.search(text):
        return pattern.sub(lambda _m: block, text, count=1)
    return text.rstrip() + "\n\n" + block + "\n"


def write_doc_section(name: str, body: str, doc: Path = DOC) -> Path:
    """Write `body` into the marked section `name` of `doc`, creating the file if missing."""
    text = doc.read_text() if doc.exists() else DOC_INTRO
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(replace_section(text, name, body))
    return doc


def markdown_table(header: list[str], rows: list[list[str]], align: str) -> str:
    """A GitHub markdown table; `align` has one of ``l``/``r`` per column."""
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
