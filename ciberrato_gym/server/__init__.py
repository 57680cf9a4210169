"""A drop-in CiberRato simulator over UDP (spec §9–§10): ``ciberrato-gym serve``.

The wire format is :mod:`ciberrato_gym.protocol`'s. ``server`` composes three pieces:
``transport`` (the UDP sockets and rate-limited warnings), ``clock`` (when the next cycle may
run: real time, or sync mode's wait for the answers, whose rule is ``answers``'s) and
``session`` (the game: registrations, viewer commands, the
:class:`~ciberrato_gym.physics.simulator.Simulator` cycle, the log that ``log`` writes, the
reference file and the summary, without sockets). ``config`` holds ``ServerConfig``, ``listen``
binds the public port before anything slow is built, ``agents`` runs ``--agent`` commands,
``cli`` parses the official simulator's flags (``flags`` checks them and binds the port;
``defaults`` holds the defaults, for ``ServerConfig`` and ``--help``) and ``bench`` measures
sync-mode speed and how soon a launched ``serve`` listens. Run as the ``ciberrato-gym``
command, ``serve`` binds its port from :mod:`ciberrato_gym.launch`, before the package imports
Gymnasium.

``Server`` and ``ServerConfig`` are imported on first use, so that ``serve`` can bind its port
before the core is imported.
"""

from __future__ import annotations

TYPE_CHECKING = False  # not typing's: ``serve`` imports this package before its bind, and typing costs ms
if TYPE_CHECKING:
    from typing import Any

    from .server import Server, ServerConfig

__all__ = ["Server", "ServerConfig"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import server

        return getattr(server, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
