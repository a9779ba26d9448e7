"""Shared by the Foxglove WebSocket tests: a free local TCP port, and whether a server listens
on one (the live bridge serves before it says so in its log)."""

import socket


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening(port: int) -> bool:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=1).close()
        return True
    except OSError:
        return False
