"""A browser viewer for CiberRato runs: live (attached to a simulator as a Viewer) and replay.

``scene`` turns labs, grids and robot records into the JSON the page draws; ``logfile`` and
``tracefile`` read recorded runs (an official or ``serve --log`` log, spec §10, and a
``ciberrato-trace/1`` file) and ``runs.load_run`` picks the reader; ``live`` is the Viewer
protocol client of spec §9.5; ``app`` is the aiohttp web application and ``cli`` the
``ciberrato-gym view`` command. Only ``app``, ``cli`` and ``live``'s server side need the
optional ``web`` extra (aiohttp); the readers use the standard library only.
"""

from ..errors import install_extra

EXTRA_MISSING = f"the browser viewer needs the web extra: {install_extra('web')}"
