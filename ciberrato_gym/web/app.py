"""The aiohttp application: the static page, the run it was started with, and live updates.

Routes: ``/`` (the page), ``/static/NAME`` (only the files the page is made of),
``/api/run`` (the replayed run, or the live scene) and ``/ws`` (live: updates out, Start and
Stop in). No route takes a path or file name, so the page can read only its own run. Requests
must name this server in their Host header, and WebSockets must come from a page of one of
those names (its Origin), whatever address it is bound to: the names are fixed when it starts
(:func:`served_names`), never taken from the request, which keeps other web sites out through
DNS rebinding or cross-site sockets.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import json
import socket
import sys
import threading
from pathlib import Path
from typing import Any

from . import EXTRA_MISSING
from .live import LiveHub

try:
    from aiohttp import WSCloseCode, WSMsgType, web
except ImportError as err:  # the optional extra is not installed: say which one
    raise ImportError(EXTRA_MISSING) from err

STATIC = Path(__file__).resolve().parent / "static"
PAGES = {"app.js": "text/javascript", "style.css": "text/css", "index.html": "text/html"}
RUN_KEY = web.AppKey("run", bytes)
HUB_KEY = web.AppKey("hub", LiveHub)
HOSTS_KEY = web.AppKey("hosts", set)
SOCKETS_KEY = web.AppKey("sockets", set)
SHUTDOWN_S = 2.0  # grace for open requests when the viewer stops
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WILDCARDS = ("0.0.0.0", "", "::")


def error_payload(message: str, source: str = "") -> dict[str, Any]:
    """What /api/run serves for a run that could not be read: the page shows ``error``.
    ``source`` is shown as a file name only: the page never gets a path."""
    return {"mode": "replay", "source": Path(source).name, "scene": None, "frames": [], "error": message}


def make_app(replay: dict[str, Any] | None = None, hub: LiveHub | None = None) -> web.Application:
    """A replay app for a run payload (``Run.to_json()``) or a live app around ``hub``."""
    app = web.Application(middlewares=[_host_guard])
    app[HOSTS_KEY] = set()
    app[SOCKETS_KEY] = set()
    app.on_shutdown.append(_close_sockets)
    if hub is not None:
        app[HUB_KEY] = hub
        app.router.add_get("/ws", _socket)
    else:
        app[RUN_KEY] = json.dumps(replay, separators=(",", ":")).encode()
    app.router.add_get("/", _index)
    app.router.add_get("/static/{name}", _static)
    app.router.add_get("/api/run", _run)
    return app


@web.middleware
async def _host_guard(request: web.Request, handler: Any) -> web.StreamResponse:
    hosts = request.app[HOSTS_KEY]
    if request.host not in hosts:  # empty until it listens: nothing is answered before that
        raise web.HTTPMisdirectedRequest(text=f"this viewer answers only to {', '.join(sorted(hosts))}")
    return await handler(request)


async def _index(request: web.Request) -> web.StreamResponse:
    return _file("index.html")


async def _static(request: web.Request) -> web.StreamResponse:
    name = request.match_info["name"]
    if name not in PAGES:
        raise web.HTTPNotFound()
    return _file(name)


def _file(name: str) -> web.Response:
    resp = web.Response(body=(STATIC / name).read_bytes(), content_type=PAGES[name], charset="utf-8")
    resp.headers["Cache-Control"] = "no-cache"
    return resp


async def _run(request: web.Request) -> web.StreamResponse:
    hub = request.app.get(HUB_KEY)
    if hub is not None:
        body = {"mode": "live", "scene": hub.scene(), "status": hub.status, "error": None}
        return web.json_response(body)
    resp = web.Response(body=request.app[RUN_KEY], content_type="application/json")
    resp.enable_compression()
    return resp


async def _socket(request: web.Request) -> web.StreamResponse:
    origin = request.headers.get("Origin")
    if origin is not None and origin.split("://", 1)[-1] not in request.app[HOSTS_KEY]:
        raise web.HTTPForbidden(text="cross-site WebSocket refused")
    hub = request.app[HUB_KEY]
    ws = web.WebSocketResponse(heartbeat=20)
    await ws.prepare(request)
    request.app[SOCKETS_KEY].add(ws)
    pusher = asyncio.ensure_future(hub.feed(ws.send_json))
    pusher.add_done_callback(lambda task: _report(task, ws))
    try:
        async for msg in ws:
            if msg.type != WSMsgType.TEXT:
                continue
            try:
                kind = json.loads(msg.data).get("cmd")
            except (ValueError, AttributeError):
                kind = None
            problem = hub.command(str(kind))
            if problem:
                await ws.send_json({"type": "notice", "text": problem})
    finally:
        pusher.cancel()
        request.app[SOCKETS_KEY].discard(ws)
    return ws


async def _close_sockets(app: web.Application) -> None:
    for ws in list(app[SOCKETS_KEY]):  # type: ignore[index]
        await ws.close(code=WSCloseCode.GOING_AWAY, message=b"viewer stopped")


def _report(task: asyncio.Task, ws: web.WebSocketResponse) -> None:
    """A feed that ended on its own (the page went away, or a bug): say why, close the socket."""
    if task.cancelled():
        return
    err = task.exception()
    if err is not None and not isinstance(err, ConnectionError):
        print(f"ciberrato-gym view: live feed failed: {err!r}", file=sys.stderr)
    asyncio.ensure_future(ws.close())


# --- running it ---------------------------------------------------------------------------


class WebViewer:
    """The app on a TCP port; ``url`` once :meth:`start` returned. Runs on the caller's loop."""

    def __init__(self, app: web.Application, host: str = "127.0.0.1", port: int = 0) -> None:
        self.app, self.host, self.port = app, host, port
        self._runner: web.AppRunner | None = None
        self.url = ""
        self.names: list[str] = []  # the host names and addresses it answers to, the URL's first

    async def start(self) -> str:
        hub = self.app.get(HUB_KEY)
        if hub is not None:
            await hub.start()
        self._runner = web.AppRunner(self.app, access_log=None, handle_signals=False, shutdown_timeout=SHUTDOWN_S)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        try:
            await site.start()
        except OSError:
            await self.stop()
            raise
        sock = site._server.sockets[0]  # type: ignore[union-attr]  # the real port when asked for 0
        self.port = sock.getsockname()[1]
        self.names = served_names(self.host)
        self.app[HOSTS_KEY].update(host_headers(self.names, self.port))
        self.url = f"http://{_bracket(self.names[0])}:{self.port}/"
        return self.url

    async def stop(self) -> None:
        hub = self.app.get(HUB_KEY)
        if hub is not None:
            hub.close()
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None


def is_loopback(host: str) -> bool:
    """Whether ``host`` (an address or a name) is this machine only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:  # a name: loopback if everything it resolves to is (Debian's 127.0.1.1)
        found = _resolve(host)
        return bool(found) and all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in found)


def served_names(host: str) -> list[str]:
    """The names a viewer bound to ``host`` answers to, the one to print first.

    Loopback: 127.0.0.1, localhost and ::1. One address or name: it and the addresses it
    resolves to. Every interface (0.0.0.0): the loopback names, the machine's names and its
    addresses, a network address first (that is what another machine would open).
    """
    if is_loopback(host):
        return _unique([host, *LOOPBACK_NAMES, *_resolve(host)])
    if host in WILDCARDS:
        network = [a for a in machine_addresses() if not is_loopback(a)]
        return _unique([*network, *LOOPBACK_NAMES, socket.gethostname(), *machine_addresses()])
    return _unique([host, *_resolve(host)])


def host_headers(names: list[str], port: int) -> set[str]:
    """Host header values (and Origin hosts) naming this viewer: ``name:port``, and ``name`` on 80."""
    out = {f"{_bracket(n)}:{port}" for n in names}
    return out | ({_bracket(n) for n in names} if port == 80 else set())


def exposure_warning(viewer: WebViewer, live: bool) -> str | None:
    """The warning for a viewer reachable from other machines, naming who can reach it."""
    if is_loopback(viewer.host):
        return None
    where = "every interface of this machine" if viewer.host in WILDCARDS else viewer.host
    reach = ", ".join(n for n in viewer.names if not is_loopback(n)) or viewer.host
    can = "watch the run and press Start and Stop" if live else "watch the run"
    return f"serving on {where}: anyone who can reach {reach} on TCP port {viewer.port} can {can}"


def machine_addresses() -> list[str]:
    """This machine's IPv4 addresses: its interfaces' (Linux) and its host name's."""
    found = list(_interface_addresses())
    found += _resolve(socket.gethostname())
    return _unique(found)


def _interface_addresses() -> list[str]:
    """Each interface's IPv4 address through the SIOCGIFADDR ioctl (Linux; none elsewhere)."""
    try:
        import fcntl
    except ImportError:  # not a Unix
        return []
    out = []
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for _, name in socket.if_nameindex():
            with contextlib.suppress(OSError):  # an interface with no IPv4 address
                req = fcntl.ioctl(sock.fileno(), 0x8915, name.encode()[:15].ljust(40, b"\0"))  # SIOCGIFADDR
                out.append(socket.inet_ntoa(req[20:24]))
    return out


def _resolve(name: str) -> list[str]:
    with contextlib.suppress(OSError, UnicodeError):
        return [str(info[4][0]) for info in socket.getaddrinfo(name, None, type=socket.SOCK_STREAM)]
    return []


def _bracket(name: str) -> str:
    return f"[{name}]" if ":" in name else name


def _unique(names: list[str]) -> list[str]:
    return [n for n in dict.fromkeys(names) if n]


class BackgroundViewer:
    """A :class:`WebViewer` on its own thread and event loop (``serve --web``, tests)."""

    def __init__(self, app: web.Application, host: str = "127.0.0.1", port: int = 0) -> None:
        self.viewer = WebViewer(app, host, port)
        self.loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self.loop.run_forever, name="ciberrato-web", daemon=True)

    @property
    def hub(self) -> LiveHub | None:
        return self.viewer.app.get(HUB_KEY)

    def start(self) -> str:
        """Start serving; returns the URL. Raises OSError if the port cannot be bound."""
        self._thread.start()
        return asyncio.run_coroutine_threadsafe(self.viewer.start(), self.loop).result(timeout=10)

    def close(self) -> None:
        if not self._thread.is_alive():
            return
        asyncio.run_coroutine_threadsafe(self.viewer.stop(), self.loop).result(timeout=10)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(timeout=5)
        self.loop.close()


def attach_background(udp_host: str, udp_port: int, http_port: int, http_host: str = "127.0.0.1") -> BackgroundViewer:
    """A live viewer of the simulator at ``udp_host:udp_port`` served on ``http_port``, started."""
    target = "127.0.0.1" if udp_host in ("0.0.0.0", "") else udp_host
    viewer = BackgroundViewer(make_app(hub=LiveHub(target, udp_port)), http_host, http_port)
    viewer.start()
    return viewer
