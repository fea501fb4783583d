"""Memory budgets: what a model and a run need, checked before anything is allocated.

Two things can outgrow a machine: a run's logs (samples times columns, see
:meth:`feedback_ik.integrator.FeedbackIK.track`) and Pinocchio's ``Data`` of a model with many
degrees of freedom. Both are refused up front, with the estimate and the way out, rather than
failing after minutes with a ``MemoryError`` or swapping the machine to a halt.

Pinocchio's ``Data``:
    ``pinocchio::DataTpl`` allocates, whatever is later computed, four ``nv x nv x nv``
    tensors of doubles for the second-order derivatives of the inverse dynamics
    (``d2tau_dqdq``, ``d2tau_dvdv``, ``d2tau_dqdv``, ``d2tau_dadq``), so one ``Data`` takes
    about :data:`DATA_BYTES_PER_NV_CUBED` ``* nv^3`` bytes (``feedback-ik-bench --urdf-scale``
    measures it): 0.86 GB at ``nv = 300``, 6.9 GB at 600, 32 GB at 1000. These tensors are
    not exposed to Python, so they cannot be freed or skipped from here. A robot holds one
    ``Data`` and a run's stepper another, and each thread that asks for forward kinematics one
    more, so a model is refused when :data:`DATA_PER_RUN` of them would exceed
    :data:`MAX_MEMORY_SHARE` of the machine's memory.

The memory that applies:
    :func:`memory_limit` is the smallest of the machine's physical memory, the memory limit of
    the process's control group (``memory.max`` in cgroup v2, ``memory.limit_in_bytes`` in v1:
    what a container or a systemd slice allows) and what the address-space and data-segment
    limits (``ulimit -v``, ``ulimit -d``) leave above what the process already holds. A budget
    is :data:`MAX_MEMORY_SHARE` of it, so that a run refused here is one that would otherwise
    die in an allocation.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import NamedTuple

from .exceptions import MemoryBudgetError

__all__ = [
    "DATA_BYTES_PER_NV_CUBED",
    "DATA_PER_RUN",
    "MAX_MEMORY_SHARE",
    "MemoryLimit",
    "budget_text",
    "cgroup_memory_limit",
    "check_model_memory",
    "largest_nv",
    "memory_budget",
    "memory_limit",
    "physical_memory",
    "pinocchio_data_bytes",
]

#: The share of the machine's memory that a run's logs, or a model's Pinocchio data, may take.
MAX_MEMORY_SHARE = 0.5

#: Bytes of one Pinocchio ``Data`` per ``nv^3``: four ``nv^3`` tensors of 8-byte doubles.
DATA_BYTES_PER_NV_CUBED = 32.0

#: Pinocchio ``Data`` buffers a robot and one run hold at once: the robot's, the stepper's and
#: one thread's forward-kinematics buffer.
DATA_PER_RUN = 3


def physical_memory() -> float:
    """The machine's memory [bytes] (16 GiB where the system does not say)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 16.0 * 2**30


class MemoryLimit(NamedTuple):
    """The memory that a job may use [bytes], and what sets it (for messages)."""

    bytes: float
    source: str


#: Where a process's cgroup v2 and v1 memory limits are, under the cgroup root.
_CGROUP_FILES = ("memory.max", "memory.limit_in_bytes")


def cgroup_memory_limit(root: Path = Path("/sys/fs/cgroup"), proc_cgroup: Path = Path("/proc/self/cgroup")) -> float:
    """The memory limit of this process's control group [bytes], or ``inf`` for none.

    Reads the group of ``proc_cgroup`` (``0::/path`` in v2, ``N:memory:/path`` in v1) under
    ``root`` and every group above it, since a parent's limit binds its children; ``max`` (or
    v1's near-2^63 "no limit") counts as none. A file that cannot be read counts as none. Which
    limit files exist is found once per process (:func:`_cgroup_limit_files`); their values are
    read at every call, so a limit changed while the process runs is seen.
    """
    limit = float("inf")
    for file in _cgroup_limit_files(root, proc_cgroup):
        try:
            text = file.read_text().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) < 2**62:
            limit = min(limit, float(text))
    return limit


@functools.lru_cache(maxsize=8)
def _cgroup_limit_files(root: Path, proc_cgroup: Path) -> tuple[Path, ...]:
    """The memory-limit files of the process's group and of every group above it, that exist
    (each folder once): what :func:`cgroup_memory_limit` reads at every call."""
    groups: list[Path] = []
    try:
        for line in proc_cgroup.read_text().splitlines():
            _, controllers, path = line.split(":", 2)
            if controllers == "" or "memory" in controllers.split(","):
                relative = path.strip().lstrip("/")
                base = root if controllers == "" else root / "memory"
                groups.append(base / relative if relative else base)
                groups.append(root / relative if relative else root)  # v1 mounted flat, or v2 seen as v1
    except (OSError, ValueError):
        groups = [root]
    folders: dict[Path, None] = {}
    for group in groups:
        for folder in (group, *group.parents):
            if not str(folder).startswith(str(root)):
                break
            folders[folder] = None
    return tuple(folder / name for folder in folders for name in _CGROUP_FILES if (folder / name).is_file())


def _resource_headroom() -> tuple[float, str]:
    """What ``ulimit -v`` and ``ulimit -d`` leave above what this process already maps
    [bytes], and which limit that is; ``inf`` where neither is set."""
    try:
        import resource
    except ImportError:  # not on this system
        return float("inf"), ""
    status: dict[str, float] = {}
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            key, _, value = line.partition(":")
            if key in ("VmSize", "VmData") and value.split():
                status[key] = float(value.split()[0]) * 1024.0
    except OSError:
        pass
    best, source = float("inf"), ""
    for name, used, what in (("RLIMIT_AS", "VmSize", "ulimit -v"), ("RLIMIT_DATA", "VmData", "ulimit -d")):
        soft = resource.getrlimit(getattr(resource, name))[0]
        if soft != resource.RLIM_INFINITY and soft >= 0:
            left = max(float(soft) - status.get(used, 0.0), 0.0)
            if left < best:
                best, source = left, f"what the {what} limit ({soft / 2**30:.3g} GiB) leaves this process"
    return best, source


def memory_limit() -> MemoryLimit:
    """The memory that applies to this process [bytes]: the smallest of the machine's memory,
    its control group's limit and what its ``ulimit -v``/``-d`` leave (see the module)."""
    physical = physical_memory()
    best = MemoryLimit(physical, f"this machine's memory ({physical / 2**30:.3g} GiB)")
    cgroup = cgroup_memory_limit()
    if cgroup < best.bytes:
        best = MemoryLimit(cgroup, f"the memory limit of this process's control group ({cgroup / 2**30:.3g} GiB)")
    headroom, source = _resource_headroom()
    if headroom < best.bytes:
        best = MemoryLimit(headroom, f"{source} ({headroom / 2**30:.3g} GiB)")
    return best


def memory_budget() -> float:
    """What one job (a run's logs, a model's Pinocchio data, a map's arrays) may take [bytes]:
    :data:`MAX_MEMORY_SHARE` of :func:`memory_limit`."""
    return MAX_MEMORY_SHARE * memory_limit().bytes


def budget_text() -> str:
    """The budget in words, for messages: ``"50% of this machine's memory (23.5 GiB)"``."""
    return f"{MAX_MEMORY_SHARE:.0%} of {memory_limit().source}"


def pinocchio_data_bytes(nv: int) -> float:
    """The estimated size of one Pinocchio ``Data`` of a model with ``nv`` velocity
    coordinates [bytes]: its ``nv^3`` tensors, which dominate from a few dozen DOF on."""
    return DATA_BYTES_PER_NV_CUBED * float(nv) ** 3


def largest_nv(memory: float | None = None) -> int:
    """The largest ``nv`` whose :data:`DATA_PER_RUN` Pinocchio ``Data`` fit in
    :data:`MAX_MEMORY_SHARE` of ``memory`` [bytes] (:func:`memory_limit` by default)."""
    budget = (memory_budget() if memory is None else MAX_MEMORY_SHARE * memory) / DATA_PER_RUN
    nv = int((budget / DATA_BYTES_PER_NV_CUBED) ** (1.0 / 3.0))
    while pinocchio_data_bytes(nv + 1) <= budget:
        nv += 1
    while nv > 0 and pinocchio_data_bytes(nv) > budget:
        nv -= 1
    return nv


def check_model_memory(nv: int, where: str) -> None:
    """Refuse a model whose Pinocchio data would not fit, before ``createData`` is called.

    Args:
        nv: The model's velocity dimension.
        where: The file or call, for the message.

    Raises:
        MemoryBudgetError: if ``nv`` exceeds :func:`largest_nv`, with the estimate, the
            limit and the reason.
    """
    limit = largest_nv()
    if nv <= limit:
        return
    one = pinocchio_data_bytes(nv)
    raise MemoryBudgetError(
        f"{where}: the model has nv = {nv}; Pinocchio's Data allocates four nv x nv x nv tensors (second-order "
        f"inverse-dynamics derivatives) whatever is computed, about {one / 2**30:.3g} GiB each Data, and a robot "
        f"with one run holds {DATA_PER_RUN} of them: more than {budget_text()}. The limit here is nv <= {limit}; "
        "lock joints (locked_joints=...) or split the model"
    )
