"""Start-up benchmark (issue 13): wall time of ``flexnet --help`` and
``flexnet info FILE`` against a bare ``python -c "import numpy, yaml"``,
measured in the same run.  ``info`` runs with the unit cache of
:mod:`flexnet.format.units` filled (as from the second run on); ``cold info`` with
an empty one, which imports pint to convert the file's units.

Run by hand on the machine being reported::

    python benchmarks/bench_startup.py            # best of 5
    python benchmarks/bench_startup.py --smoke    # best of 1 (CI smoke run)

Each figure is the best wall-clock time of fresh processes
(``time.perf_counter`` around ``subprocess.run``), printed with its ratio to
the baseline and the target ratio.  The heavy modules each command loaded are
listed, so a regression shows where it comes from.  Every command runs once
before the timing, which fills the unit cache and the bytecode cache (see
:func:`cache_env`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SR4DOF = ROOT / "mechanisms" / "sr4dof.yaml"

#: Modules that only some commands need (each costs tens of milliseconds or more).
HEAVY = [
    "numpy",
    "scipy",
    "scipy.sparse",
    "scipy.sparse.linalg",
    "scipy.optimize",
    "scipy.stats",
    "scipy.signal",
    "networkx",
    "pydantic",
    "pint",
    "matplotlib",
    "sympy",
    "xarray",
    "dask",
    "control",
    "openseespy",
]

#: Command → largest accepted ratio to the baseline (wall time).
TARGETS = {"--help": 2.0, "info": 6.0}


def flexnet_command() -> list[str]:
    """The ``flexnet`` console script of this interpreter's environment, else ``python -m flexnet``."""
    script = Path(sys.executable).with_name("flexnet")
    if script.exists():
        return [str(script)]
    found = shutil.which("flexnet")
    return [found] if found else [sys.executable, "-m", "flexnet"]


def cases() -> dict[str, list[str]]:
    flexnet = flexnet_command()
    return {
        "baseline": [sys.executable, "-c", "import numpy, yaml"],
        "--help": [*flexnet, "--help"],
        "info": [*flexnet, "info", str(SR4DOF)],
        "cold info": [*flexnet, "info", str(SR4DOF)],
        "import flexnet": [sys.executable, "-c", "import flexnet"],
        "modes": [*flexnet, "modes", str(SR4DOF)],
    }


def cache_env(warm: str, cold: bool) -> dict[str, str]:
    """The environment of a run: the unit cache in ``warm`` (filled), or in a new empty folder.

    Bytecode is written to and read from ``warm/pycache`` (``PYTHONPYCACHEPREFIX``),
    for the baseline's modules as for flexnet's, even where the environment sets
    ``PYTHONDONTWRITEBYTECODE``: an installed package has its bytecode (pip
    compiles it), and timing the compilation of flexnet's sources would measure
    a checkout that forbids caching, not the start-up a user sees."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(Path(warm) / "pycache")
    env["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="flexnet-cold-") if cold else warm
    return env


def best_time(argv: list[str], repeats: int, warm: str, cold: bool = False) -> float:
    """Best wall time [s] of ``repeats`` fresh runs of ``argv`` (output discarded)."""
    best = float("inf")
    for _ in range(repeats):
        env = cache_env(warm, cold)
        start = time.perf_counter()
        done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT, env=env)
        elapsed = time.perf_counter() - start
        if cold:
            shutil.rmtree(env["XDG_CACHE_HOME"], ignore_errors=True)
        if done.returncode != 0:
            raise SystemExit(f"`{' '.join(argv)}` failed:\n{done.stderr.decode()}")
        best = min(best, elapsed)
    return best


_PROBE = """
import json, sys
from flexnet.cli import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)), file=sys.stderr)
"""


def heavy_modules(args: list[str], env: dict[str, str]) -> list[str]:
    """Which of :data:`HEAVY` a CLI invocation imports."""
    probe = _PROBE.format(heavy=HEAVY)
    done = subprocess.run(
        [sys.executable, "-c", probe, *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        cwd=ROOT,
        env=env,
    )
    return json.loads(done.stderr.decode().strip().splitlines()[-1])


def machine() -> str:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"nproc {cores}, python {platform.python_version()}, {platform.machine()}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="one run per figure")
    parser.add_argument("--repeats", type=int, default=5, help="runs per figure; the best counts (default 5)")
    options = parser.parse_args()
    repeats = 1 if options.smoke else options.repeats
    print(f"flexnet start-up, best of {repeats} fresh processes; {machine()}")
    with tempfile.TemporaryDirectory(prefix="flexnet-warm-") as warm:
        for argv in cases().values():  # fill the unit cache and the bytecode cache
            subprocess.run(argv, capture_output=True, cwd=ROOT, env=cache_env(warm, False))
        times = {name: best_time(argv, repeats, warm, name == "cold info") for name, argv in cases().items()}
        _report(times, warm)
    return 0


def _report(times: dict[str, float], warm: str) -> None:
    base = times["baseline"]
    print(f"{'case':<16} {'wall [s]':>9} {'ratio':>7}  target")
    for name, seconds in times.items():
        ratio = seconds / base
        target = "-"
        if name in TARGETS:
            target = f"<= {TARGETS[name]:g}x  {'met' if ratio <= TARGETS[name] else 'MISSED'}"
        print(f"{name:<16} {seconds:>9.3f} {ratio:>6.2f}x  {target}")
    print("heavy modules imported:")
    for name, args, cold in (("--help", ["--help"], False), ("info", ["info", str(SR4DOF)], False),
                             ("cold info", ["info", str(SR4DOF)], True)):  # fmt: skip
        env = cache_env(warm, cold)
        print(f"  flexnet {name}: {', '.join(heavy_modules(args, env)) or 'none'}")
        if cold:
            shutil.rmtree(env["XDG_CACHE_HOME"], ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
