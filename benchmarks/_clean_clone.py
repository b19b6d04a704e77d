"""Shared by the benchmarks of a fresh install: a clean clone in a fresh virtual environment,
the machine's description, and CPU accounting (user, system and hypervisor steal time).

A "fresh install" here is ``git clone`` of the repository's committed HEAD into a temporary
folder and ``pip install --no-deps -e <clone>`` into a new virtual environment that sees this
interpreter's packages (``--system-site-packages``): the clone has no numba cache, so its first
run compiles every kernel, exactly as a new user's does.  The dependencies are this
interpreter's (none is installed); pip builds the editable install with its usual isolated
build backend (setuptools, wheel).
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def machine() -> dict[str, object]:
    """CPU model, core count, memory, OS and Python of this machine."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = round(int(line.split()[1]) / 1024**2, 1)
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "memory_gib": mem,
            "os": f"{platform.system()} {platform.release()}",
            "python": platform.python_version()}


def _cpu_ticks() -> dict[str, int] | None:
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except (OSError, IndexError):
        return None
    names = ("user", "nice", "system", "idle", "iowait", "irq", "softirq", "steal")
    return {n: int(v) for n, v in zip(names, fields, strict=False)}


@dataclass
class Timed:
    """Wall time of a command, its children's CPU time, the machine's steal and idle fractions
    over it (steal: CPU time the hypervisor gave to other guests) and the CPU time other
    processes of this machine used meanwhile (a busy neighbour slows every figure)."""

    wall_s: float
    user_s: float
    sys_s: float
    steal_pct: float | None
    idle_pct: float | None
    returncode: int
    others_cpu_s: float | None = None
    stdout: str = ""
    stderr: str = ""
    extra: dict = field(default_factory=dict)


def timed_run(cmd: list[str], *, cwd: Path, env: dict[str, str], timeout: float = 3600.0
              ) -> Timed:
    before = os.times()
    ticks0 = _cpu_ticks()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    wall = time.perf_counter() - t0
    after = os.times()
    ticks1 = _cpu_ticks()
    steal = idle = others = None
    user = after.children_user - before.children_user
    system = after.children_system - before.children_system
    if ticks0 and ticks1:
        d = {k: ticks1[k] - ticks0.get(k, 0) for k in ticks1}
        total = sum(d.values()) or 1
        steal = 100.0 * d.get("steal", 0) / total
        idle = 100.0 * (d.get("idle", 0) + d.get("iowait", 0)) / total
        hz = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
        busy = sum(d.get(k, 0) for k in ("user", "nice", "system", "irq", "softirq")) / hz
        others = max(0.0, busy - user - system)
    return Timed(wall, user, system, steal, idle, proc.returncode, others_cpu_s=others,
                 stdout=proc.stdout, stderr=proc.stderr)


def wait_quiet(max_wait_s: float, threshold: float = 0.3, sample_s: float = 5.0) -> float:
    """Wait (up to ``max_wait_s``) until the other processes of this machine use less than
    ``threshold`` of one core over ``sample_s``; returns that load (cores)."""
    deadline = time.monotonic() + max_wait_s
    hz = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    while True:
        t0 = _cpu_ticks()
        time.sleep(sample_s)
        t1 = _cpu_ticks()
        if not (t0 and t1):
            return float("nan")
        busy = sum(t1[k] - t0[k] for k in ("user", "nice", "system", "irq", "softirq"))
        load = busy / hz / sample_s
        if load < threshold or time.monotonic() > deadline:
            return load


class CleanInstall:
    """A clean clone of ``repo``'s HEAD installed in a fresh virtual environment (context
    manager; removed on exit unless ``keep``)."""

    def __init__(self, repo: Path = REPO, keep: bool = False) -> None:
        self.repo = Path(repo)
        self.keep = keep
        self.root = Path(tempfile.mkdtemp(prefix="dualarc-bench-"))
        self.clone = self.root / "dualarc"
        self.venv = self.root / "venv"
        self.work = self.root / "work"

    def __enter__(self) -> CleanInstall:
        subprocess.run(["git", "clone", "-q", str(self.repo), str(self.clone)], check=True)
        self.commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=self.clone,
                                     capture_output=True, text=True, check=True).stdout.strip()
        subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(self.venv)],
                       check=True)
        subprocess.run([str(self.python), "-m", "pip", "install", "-q", "--no-deps",
                        "-e", str(self.clone)], check=True)
        self.work.mkdir()
        where = subprocess.run([str(self.python), "-c", "import dualarc; print(dualarc.__file__)"],
                               cwd=self.work, capture_output=True, text=True, check=True)
        if not where.stdout.strip().startswith(str(self.clone)):
            raise RuntimeError(f"the fresh environment imports dualarc from {where.stdout}")
        return self

    def __exit__(self, *exc: object) -> None:
        if not self.keep:
            shutil.rmtree(self.root, ignore_errors=True)

    @property
    def python(self) -> Path:
        return self.venv / "bin" / "python"

    @property
    def dualarc(self) -> Path:
        return self.venv / "bin" / "dualarc"

    def env(self) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
        env["PATH"] = f"{self.venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
        env["VIRTUAL_ENV"] = str(self.venv)
        env.pop("PYTHONPATH", None)
        data = self.repo.parent / "shared" / "data"
        if "DUALARC_SHARED_DATA" not in env and data.is_dir():
            env["DUALARC_SHARED_DATA"] = str(data)
        return env


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"
