"""Child processes that die with the process that started them: the viewer's meshcat server
and the worker pools of :func:`~feedback_ik.batch.solve_many` and
:func:`~feedback_ik.reach.reachability_map`, so that no orphan (170 MB a pool worker) outlives
a parent killed by ``SIGKILL``, the out-of-memory killer's signal.

On Linux the kernel sends the child ``SIGTERM`` when its parent ends (``PR_SET_PDEATHSIG``);
everywhere, a watcher thread ends the child when its parent process id changes.
"""

from __future__ import annotations

import ctypes
import os
import signal
import threading
import time

#: How often the watcher thread looks at the parent process id [s].
WATCH_PERIOD = 0.5


def die_with_parent(parent: int) -> None:
    """End this process when process ``parent`` (its parent) ends, however it ends.

    Args:
        parent: The parent's process id, read in the parent (``os.getpid()`` there): a child
            whose parent is already gone by the time it runs this ends at once.
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(0)

    def watch() -> None:
        while True:
            time.sleep(WATCH_PERIOD)
            if os.getppid() != parent:
                os._exit(0)

    threading.Thread(target=watch, daemon=True, name="die-with-parent").start()
