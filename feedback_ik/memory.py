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
"""

from __future__ import annotations

import os

from .exceptions import MemoryBudgetError

__all__ = [
    "DATA_BYTES_PER_NV_CUBED",
    "DATA_PER_RUN",
    "MAX_MEMORY_SHARE",
    "check_model_memory",
    "largest_nv",
    "memory_budget",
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


def memory_budget() -> float:
    """What one job (a run's logs, a model's Pinocchio data, a map's arrays) may take [bytes]:
    :data:`MAX_MEMORY_SHARE` of the machine's memory."""
    return MAX_MEMORY_SHARE * physical_memory()


def pinocchio_data_bytes(nv: int) -> float:
    """The estimated size of one Pinocchio ``Data`` of a model with ``nv`` velocity
    coordinates [bytes]: its ``nv^3`` tensors, which dominate from a few dozen DOF on."""
    return DATA_BYTES_PER_NV_CUBED * float(nv) ** 3


def largest_nv(memory: float | None = None) -> int:
    """The largest ``nv`` whose :data:`DATA_PER_RUN` Pinocchio ``Data`` fit in
    :data:`MAX_MEMORY_SHARE` of ``memory`` [bytes] (this machine's by default)."""
    budget = MAX_MEMORY_SHARE * (physical_memory() if memory is None else memory) / DATA_PER_RUN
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
        f"with one run holds {DATA_PER_RUN} of them: more than {MAX_MEMORY_SHARE:.0%} of this machine's "
        f"{physical_memory() / 2**30:.3g} GiB. The limit here is nv <= {limit}; lock joints (locked_joints=...) "
        "or split the model"
    )
