"""A drop-in CiberRato simulator over UDP (spec §9–§10): ``ciberrato-gym serve``.

``protocol`` turns datagrams into core objects and back, ``log`` writes the ``--log`` file,
``server`` runs the cycle loop over the :class:`~ciberrato_gym.physics.simulator.Simulator`
core, ``answers`` decides when a robot has finished answering (sync mode), ``cli`` parses the
official simulator's flags and ``bench`` measures sync-mode speed.
"""

from .server import Server, ServerConfig

__all__ = ["Server", "ServerConfig"]
