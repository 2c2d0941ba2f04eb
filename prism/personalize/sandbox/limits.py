"""Resource limits for the processes that run reward code (sandbox workers, training workers)."""
from __future__ import annotations

import math

__all__ = ["apply_limits", "DEFAULT_MEMORY_MB"]

DEFAULT_MEMORY_MB = 512     # address space a sandbox worker may allocate beyond its start-up size


def _vm_size_bytes() -> int:
    """The current process's address-space size (VmSize), 0 where /proc is not available."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def apply_limits(memory_mb: float | None = None, *, headroom: bool = False, cpu_s: float | None = None,
                 no_files: bool = False, no_core: bool = True) -> dict[str, int]:
    """Set resource limits on the *current* process (call it first thing in a worker).

    memory_mb: address-space limit (RLIMIT_AS) in MiB; with ``headroom=True`` it is added to the
      process's current address-space size (robust against however much numpy/BLAS reserved at
      import).  Note: CUDA reserves huge virtual ranges, so do not put an RLIMIT_AS on a process
      that will use a GPU; limit its children or rely on cgroups instead.
    cpu_s: CPU-seconds limit (RLIMIT_CPU; SIGXCPU then kills the process).
    no_files: RLIMIT_FSIZE = 0, i.e. the process cannot grow any file (pipes and already-sized
      shared-memory mappings still work).  Only for processes that never need to write files.
    no_core: no core dumps.
    Soft and hard limits are both set, so the process cannot raise them again.  Returns the limits
    applied (name -> value).  Silently skips limits the platform does not support.
    """
    try:
        import resource
    except ImportError:  # pragma: no cover - non-POSIX
        return {}
    applied: dict[str, int] = {}

    def _set(name: str, value: int) -> None:
        lim = getattr(resource, name, None)
        if lim is None:
            return
        soft, hard = resource.getrlimit(lim)
        if hard != resource.RLIM_INFINITY:
            value = min(value, hard)
        resource.setrlimit(lim, (value, value))
        applied[name] = value

    if memory_mb is not None:
        limit = int(memory_mb * 1024 * 1024)
        if headroom:
            limit += _vm_size_bytes()
        _set("RLIMIT_AS", limit)
    if cpu_s is not None:
        _set("RLIMIT_CPU", max(1, int(math.ceil(cpu_s))))
    if no_files:
        _set("RLIMIT_FSIZE", 0)
    if no_core:
        _set("RLIMIT_CORE", 0)
    return applied
