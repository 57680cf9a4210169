"""The aiohttp application: the static page, the run it was started with, and live updates.

Routes: ``/`` (the page), ``/static/NAME`` (only the files the page is made of),
``/api/run`` (the replayed run, or the live scene) and ``/ws`` (live: updates out, Start and
Stop in). No route takes a path or file name, so the page can read only its own run. Requests
must name this server in their Host header (and WebSockets come from its own pages), which
keeps other web sites out through DNS rebinding or cross-site sockets.
"""

from __future__ import annotations

import asyncio
import json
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


def error_payload(message: str, source: str = "") -> dict[str, Any]:
    """What /api/run serves for a run that could not be read: the page shows ``error``."""
    return {"mode": "replay", "source": source, "scene": None, "frames": [], "error": message}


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
    if hosts and request.host not in hosts:
        raise web.HTTPMisdirectedRequest(text=f"this viewer answers only to {sorted(hosts)[0]}")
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
    if origin is not None and origin.split("://", 1)[-1] != request.host:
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
        shown = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        self.app[HOSTS_KEY].update(_allowed_hosts(self.host, self.port))
        self.url = f"http://{shown}:{self.port}/"
        return self.url

    async def stop(self) -> None:
        hub = self.app.get(HUB_KEY)
        if hub is not None:
            hub.close()
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None


def _allowed_hosts(host: str, port: int) -> set[str]:
    """Host headers accepted: loopback names when bound to loopback; anything otherwise."""
    if host not in ("127.0.0.1", "localhost", "::1"):
        return set()  # bound to a network address on purpose: names are the user's business
    return {f"{name}:{port}" for name in ("127.0.0.1", "localhost", "[::1]")}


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
