"""What made a run: library versions, the CPU and its SIMD level.

A run is bit-identical only on the same machine and build: numpy dispatches
its transcendental and reduction kernels on the CPU's SIMD level (SSE4.2,
AVX2, AVX-512), numba compiles for the host CPU, and a new numpy, numba or
MuJoCo may change the last bit of a float. Across machines a run is the same
*statistically*, not bit for bit. ``run.json`` therefore records
:func:`build_info`, and ``evorob resume`` / ``evorob show`` name whatever
differs on the machine at hand (:func:`build_differences`).
"""

from __future__ import annotations

import platform
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["LIBRARIES", "build_differences", "build_info", "cpu_model", "simd_level"]

# The libraries whose version can change a run's numbers.
LIBRARIES = ("evorob", "numpy", "numba", "llvmlite", "scipy", "mujoco", "dask")

# numpy's names for its dispatch targets, best first: the x86-64 micro-
# architecture levels of numpy >= 2.4 (X86_V4 = AVX-512 "Skylake-X", X86_V3 =
# AVX2 + FMA, X86_V2 = SSE4.2), else the older names of the same levels.
_SIMD_LEVELS = ("AVX512_SPR", "AVX512_ICL", "X86_V4", "X86_V3", "X86_V2")
_SIMD_LEVELS_OLD = ("AVX512_SPR", "AVX512_ICL", "AVX512_SKX", "AVX2", "SSE42")


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else ``platform``)."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text(errors="replace").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def simd_level() -> str:
    """The best SIMD level numpy dispatches to on this machine, e.g. ``"AVX512_SKX"``.

    Features switched off with ``NPY_DISABLE_CPU_FEATURES`` count as absent
    (e.g. ``NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4 AVX512_ICL AVX512_SPR"``
    runs numpy's SSE4.2 kernels, as on a CPU without AVX2).
    """
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # pragma: no cover - numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as features
    levels = _SIMD_LEVELS if "X86_V2" in features else _SIMD_LEVELS_OLD
    for level in levels:
        if features.get(level):
            return level
    return "baseline"


def _numba_cpu() -> str | None:
    try:
        from llvmlite import binding
        from numba.core import config
    except ImportError:  # pragma: no cover - numba is a dependency
        return None
    return config.CPU_NAME or binding.get_host_cpu_name()


def build_info() -> dict[str, Any]:
    """Versions, CPU model, SIMD level and numba's target CPU of this process."""
    info: dict[str, Any] = {name: _version(name) for name in LIBRARIES}
    info["python"] = platform.python_version()
    info["platform"] = platform.platform()
    info["cpu"] = cpu_model()
    info["simd"] = simd_level()
    info["numba_cpu"] = _numba_cpu()
    return info


def build_differences(recorded: dict[str, Any] | None) -> list[str]:
    """What differs between a run's recorded build and this machine's.

    Args:
        recorded: the ``build`` entry of a run's ``run.json`` (None for runs
            made before it was recorded).

    Returns:
        One line per difference, e.g. ``"numpy 2.4.6 here, 2.3.1 in the run"``;
        empty when everything matches.
    """
    if not recorded:
        return ["the run does not record its build (made by an older evorob)"]
    here = build_info()
    lines = []
    for key, value in here.items():
        if key == "platform":
            continue  # kernel release etc.: informative, not a cause of drift
        then = recorded.get(key)
        if then != value:
            lines.append(f"{key} {value} here, {then} in the run")
    return lines
