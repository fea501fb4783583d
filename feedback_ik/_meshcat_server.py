"""The meshcat server a :class:`~feedback_ik.viewer.Viewer` starts: meshcat's own
ZMQ-to-websocket bridge, with its web server bound to 127.0.0.1 only, and tied to the
process that started it (:func:`feedback_ik._processes.die_with_parent`).

meshcat 0.3's server calls tornado's ``Application.listen(port)`` without an address, which
listens on every interface (``0.0.0.0`` and ``[::]``): anyone on the network could open the
scene. Here ``listen`` always binds to loopback (the ZMQ socket already does). The server
also exits when its parent does, however the parent ends (``SIGTERM``, ``SIGKILL``, a crash):
on Linux the kernel sends it ``SIGTERM`` (``PR_SET_PDEATHSIG``), and everywhere a watcher
thread exits when the parent process id changes.

Run as ``python -m feedback_ik._meshcat_server``; it prints ``zmq_url=...`` and
``web_url=...`` as meshcat's server does.
"""

from __future__ import annotations

import os
import sys

from feedback_ik._processes import die_with_parent

LOOPBACK = "127.0.0.1"


def main() -> None:
    import tornado.web
    from meshcat.servers import zmqserver

    listen = tornado.web.Application.listen

    def listen_on_loopback(self, port, address="", **kwargs):
        return listen(self, port, address=LOOPBACK, **kwargs)

    tornado.web.Application.listen = listen_on_loopback
    die_with_parent(int(sys.argv[1]) if len(sys.argv) > 1 else os.getppid())
    sys.argv = sys.argv[:1]
    zmqserver.main()


if __name__ == "__main__":
    main()
