"""Where a run was computed: the machine, the numerical libraries, their threads and the code.

Results are bitwise reproducible on the same CPU model with the same ``environment.lock``; on
another CPU the floating-point paths of MuJoCo's physics, of the software renderer and of BLAS may
differ (vector extensions, kernels chosen at run time, thread counts), so a re-run there is
statistically, not bitwise, equivalent. Every timing file therefore carries :func:`provenance`,
and a re-run's report can say where its machine differs from the committed run's
(:func:`differences`).
"""
from __future__ import annotations

import functools
import importlib.metadata
import os
import platform
import subprocess
import sys
from pathlib import Path

from dyngrasp.infra.paths import REPO_ROOT

VECTOR_FLAGS = ("sse4_1", "sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512bw", "avx512vl",
                "avx512_vnni", "avx512_bf16", "amx_tile", "neon", "asimd", "sve")
"""CPU flags that decide which floating-point kernels MuJoCo, OpenBLAS, MKL and the renderer run."""
PACKAGES = ("mujoco", "torch", "numpy", "scipy", "trimesh", "pandas")
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _cpuinfo() -> dict[str, str]:
    """The first processor's ``/proc/cpuinfo`` fields (empty where there is none)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return {}
    out: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            if out:
                break
            continue
        key, _, value = line.partition(":")
        out.setdefault(key.strip().lower(), value.strip())
    return out


def available_cores() -> int:
    """Cores this process may run on (the affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


@functools.lru_cache(maxsize=1)
def machine() -> dict:
    """CPU model (vendor, family, model number), its vector extensions, cores usable, OS."""
    info = _cpuinfo()
    flags = set(info.get("flags", info.get("features", "")).split())
    cores = available_cores()
    return {"cpu_model": info.get("model name") or platform.processor() or platform.machine() or "unknown",
            "cpu_vendor": info.get("vendor_id", ""), "cpu_family": info.get("cpu family", ""),
            "cpu_model_number": info.get("model", ""),
            "vector_extensions": [f for f in VECTOR_FLAGS if f in flags],
            "cores": cores, "machine": platform.machine(), "os": platform.platform(),
            "python": platform.python_version()}


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


@functools.lru_cache(maxsize=1)
def libraries() -> dict:
    """Versions of the numerical packages, NumPy's BLAS build and PyTorch's math library."""
    out: dict = {p: _version(p) for p in PACKAGES}
    import numpy as np
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        out["numpy_blas"] = f"{blas.get('name', '?')} {blas.get('version', '?')}"
    except Exception:  # noqa: BLE001 - a NumPy without the dict form: say so, do not fail a stage
        out["numpy_blas"] = "unknown"
    if out["torch"] is not None:
        import torch
        info = torch.__config__.parallel_info()
        # "Intel(R) Math Kernel Library Version 2024.2-Product Build ...": the version is 2024.2
        mkl = [ln.split("Version", 1)[1].split()[0].split("-")[0] for ln in info.splitlines()
               if "Math Kernel Library Version" in ln]
        out["torch_math_library"] = (f"MKL {mkl[0]}" if mkl else
                                     "MKL" if torch.backends.mkl.is_available() else "no MKL")
    return out


def threads() -> dict:
    """Thread settings of this process: the environment's BLAS/OpenMP variables and PyTorch's pool."""
    out: dict = {v: os.environ.get(v) for v in THREAD_VARS}
    torch = sys.modules.get("torch")
    out["torch_threads"] = int(torch.get_num_threads()) if torch is not None else None
    return out


def code(root: Path = REPO_ROOT) -> dict:
    """The git commit checked out at ``root`` and whether tracked files differ from it (None outside
    git). What a stage's result depends on is in ``dvc.lock``: the digest of every code folder."""
    def git(*args):
        try:
            r = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError):
            return None
        return r.stdout.strip() if r.returncode == 0 else None
    commit = git("rev-parse", "HEAD")
    dirty = git("status", "--porcelain", "--untracked-files=no")
    return {"git_commit": commit, "git_dirty": None if commit is None or dirty is None else bool(dirty)}


def provenance() -> dict:
    """Everything above, as written into every timing file under ``provenance``."""
    return {"machine": machine(), "libraries": libraries(), "threads": threads(), "code": code()}


MACHINE_KEYS = ("cpu_model", "cpu_vendor", "cpu_family", "cpu_model_number", "vector_extensions", "cores")
"""The machine fields that decide floating-point paths (the OS and Python build are reported, not compared)."""


def differences(a: dict | None, b: dict | None) -> list[str]:
    """Where two provenance records differ in what can change floating-point results: the machine's
    CPU and the library builds. Lines such as ``"cpu_model: Intel Xeon -> AMD EPYC"``; a missing
    record is one line too."""
    if not a or not b:
        return ["provenance: not recorded by " + ("both runs" if not a and not b else
                                                   "the committed run" if not a else "the re-run")]
    out = []
    for section, keys in (("machine", MACHINE_KEYS), ("libraries", None)):
        sa, sb = a.get(section) or {}, b.get(section) or {}
        for k in keys or sorted(set(sa) | set(sb)):
            if sa.get(k) != sb.get(k):
                out.append(f"{k}: {_show(sa.get(k))} -> {_show(sb.get(k))}")
    return out


def _show(v) -> str:
    if isinstance(v, list):
        return " ".join(v) or "none"
    return "not recorded" if v is None else str(v)


def cpu_line(m: dict) -> str:
    """The CPU model and its cores, e.g. ``"AMD EPYC 7B13, 2 cores"``, from a :func:`machine` record."""
    return f"{m.get('cpu_model') or 'unknown CPU'}, {m.get('cores', '?')} cores"


def describe(p: dict | None) -> str:
    """One line for a report header: CPU, extensions, cores and the library builds (the commit stays
    in the timing records; the code a result depends on is identified by ``dvc.lock``)."""
    if not p:
        return "not recorded"
    m, lib = p.get("machine", {}), p.get("libraries", {})
    ext = ", ".join(m.get("vector_extensions") or []) or "no vector extensions recorded"
    libs = ", ".join(f"{name} {lib[key]}" for name, key in (("MuJoCo", "mujoco"), ("PyTorch", "torch"),
                                                           ("NumPy", "numpy")) if lib.get(key))
    extra = "; ".join(x for x in (lib.get("numpy_blas") and f"NumPy BLAS {lib['numpy_blas']}",
                                  lib.get("torch_math_library")) if x)
    fam = f" (family {m['cpu_family']}, model {m['cpu_model_number']})" if m.get("cpu_family") else ""
    return (f"{m.get('cpu_model') or 'unknown CPU'}{fam}, {m.get('cores', '?')} cores, {ext}; {libs}"
            + (f" ({extra})" if extra else ""))
