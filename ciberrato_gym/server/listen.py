"""The public registration port, bound before anything slow is built (stdlib only).

``ciberrato-gym serve`` binds it first thing, so a registration sent while the world is
still being built waits in the kernel's queue and is answered in the first cycle: pClient
sends its registration once and gives up after 2 s (spec §9.2).
"""

from __future__ import annotations

import socket


def bind_public(host: str, port: int) -> socket.socket:
    """A UDP socket bound to ``host:port``, without SO_REUSEADDR (the original sets it, §9.1):
    a taken port is an error, not a shared one."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    return sock


def reach_warning(host: str) -> str | None:
    """Who besides this machine can reach a server bound to ``host``; None for a loopback address."""
    import ipaddress  # after the bind: this module is imported before it

    try:
        address = ipaddress.ip_address(socket.gethostbyname(host))
    except (OSError, ValueError):
        return None
    if address.is_loopback:
        return None
    who = (
        "every host that can route to this machine (all its interfaces)"
        if address.is_unspecified
        else (f"every host that can reach {address}")
    )
    return (
        f"--host {host} is not a loopback address: {who} can register robots and viewers, "
        "and a viewer can start, stop and reset the run"
    )
