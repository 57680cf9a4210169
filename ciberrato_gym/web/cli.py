"""``ciberrato-gym view``: replay a recorded run, or watch a live one, in a web browser.

``view RUN`` serves one run file (simulator log or ciberrato-trace/1); ``view --live
[HOST:]PORT`` attaches to a running simulator as a Viewer. The URL is the first line printed;
``--open`` also opens it in the default browser. Stops with Ctrl-C.
"""

from __future__ import annotations

import argparse
import asyncio
import socket
import sys
import threading
import webbrowser
from typing import Any

from ..server.defaults import DEFAULT_WEB_PORT

PROG = "ciberrato-gym view"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="A browser viewer: replay a log or trace, or watch a live simulator (--live).",
        allow_abbrev=False,
    )
    ap.add_argument("run", nargs="?", help="a simulator log (--log) or a ciberrato-trace/1 .jsonl file")
    ap.add_argument("--live", metavar="[HOST:]PORT", help="attach to the simulator at HOST:PORT as a viewer")
    ap.add_argument(
        "--port", type=int, default=DEFAULT_WEB_PORT, help=f"web port (default {DEFAULT_WEB_PORT}, 0 = any)"
    )
    ap.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this machine only)")
    ap.add_argument(
        "--live-bind",
        metavar="ADDR",
        help="local address the live link listens on for the simulator's datagrams (default 127.0.0.1 "
        "for a simulator on this machine, else the one address the routes use to reach it)",
    )
    ap.add_argument("--open", action="store_true", help="open the page in the default web browser")
    ap.add_argument("--exit-with-stdin", action="store_true", help=argparse.SUPPRESS)  # serve --web's child
    return ap


def _fail(message: str) -> int:
    print(f"{PROG}: {message}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if (args.run is None) == (args.live is None):
        return _fail("give either a RUN file or --live [HOST:]PORT")
    if not 0 <= args.port < 65536:
        return _fail(f"--port {args.port}: not a port number")
    try:
        from .app import make_app
    except ImportError as err:
        return _fail(str(err))
    app = _live_app(args.live, args.live_bind, make_app) if args.live else _replay_app(args.run, make_app)
    if isinstance(app, int):
        return app
    try:
        asyncio.run(_serve(app, args))
    except KeyboardInterrupt:
        return 0
    except OSError as err:
        return _fail(f"cannot serve on {args.host}:{args.port}: {err.strerror or err} (try --port 0)")
    return 0


def _replay_app(path: str, make_app: Any) -> Any:
    from ..formats import FormatError
    from .runs import load_run

    try:
        run = load_run(path)
    except OSError as err:
        return _fail(f"{path}: cannot be read ({err.strerror or err})")
    except FormatError as err:  # readable, but not a run: nothing to serve
        return _fail(str(err))
    if run.error:
        print(f"{PROG}: warning: {run.error}", file=sys.stderr)
    return make_app(replay=run.to_json())


def _live_app(target: str, bind: str | None, make_app: Any) -> Any:
    from .live import LiveHub, local_address, parse_target

    try:
        host, port = parse_target(target)
    except ValueError as err:
        return _fail(f"--live {err}")
    try:
        info = socket.getaddrinfo(host, port, family=socket.AF_INET, type=socket.SOCK_DGRAM)
    except OSError:
        return _fail(f"--live {target}: unknown host {host!r}")
    if bind is None:
        try:
            local_address(str(info[0][4][0]))
        except OSError as err:
            return _fail(f"--live {target}: no route to {host} ({err.strerror or err})")
    return make_app(hub=LiveHub(host, port, bind))


async def _serve(app: Any, args: argparse.Namespace) -> None:
    from .app import WebViewer, exposure_warning

    viewer = WebViewer(app, args.host, args.port)
    url = await viewer.start()
    print(url, flush=True)
    warning = exposure_warning(viewer, live=args.live is not None)
    if warning:
        print(f"{PROG}: warning: {warning}", file=sys.stderr, flush=True)
    print(f"{PROG}: serving {args.run or 'the live run at ' + args.live} (Ctrl-C to stop)", file=sys.stderr, flush=True)
    if args.open:
        webbrowser.open(url)
    done = asyncio.Event()
    if args.exit_with_stdin:
        _on_stdin_eof(lambda: asyncio.get_running_loop().call_soon_threadsafe(done.set))
    try:
        await done.wait()
    finally:
        await viewer.stop()


def _on_stdin_eof(callback: Any) -> None:
    """Call ``callback`` (from a daemon thread) when stdin closes: the parent has gone."""
    loop = asyncio.get_running_loop()

    def watch() -> None:
        sys.stdin.buffer.read()
        loop.call_soon_threadsafe(callback)

    threading.Thread(target=watch, name="stdin-watch", daemon=True).start()
