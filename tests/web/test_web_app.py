"""The viewer's web side without a browser: which Host and Origin it answers (DNS rebinding),
what it prints off loopback, and the ``view`` command's refusals (issue 22, issue 24).

Every server here listens on loopback; names of other machines are only ever sent as headers.
"""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import aiohttp
import pytest
from test_web_readers import OFFICIAL_LOG

from ciberrato_gym.web.app import (
    WebViewer,
    error_payload,
    exposure_warning,
    host_headers,
    machine_addresses,
    make_app,
    served_names,
)
from ciberrato_gym.web.live import LiveHub
from ciberrato_gym.web.runs import load_run

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT = aiohttp.ClientTimeout(total=10)


async def _statuses(viewer: WebViewer, requests: list[tuple[str, dict[str, str]]]) -> list[int]:
    """The status of each (path, headers) request; ``/ws`` is opened as a WebSocket."""
    out = []
    async with aiohttp.ClientSession(timeout=TIMEOUT) as session:
        for path, headers in requests:
            url = f"http://127.0.0.1:{viewer.port}{path}"
            if path == "/ws":
                try:
                    async with session.ws_connect(url, headers=headers) as ws:
                        await ws.close()
                    out.append(101)
                except aiohttp.WSServerHandshakeError as err:
                    out.append(err.status)
            else:
                async with session.get(url, headers=headers) as resp:
                    out.append(resp.status)
    return out


def _run_live_viewer(requests: list[tuple[str, dict[str, str]]]) -> tuple[list[int], int]:
    async def scenario() -> tuple[list[int], int]:
        viewer = WebViewer(make_app(hub=LiveHub("127.0.0.1", 9)), "127.0.0.1", 0)
        await viewer.start()
        try:
            filled = [(path, {k: v.format(port=viewer.port) for k, v in h.items()}) for path, h in requests]
            return await _statuses(viewer, filled), viewer.port
        finally:
            await viewer.stop()

    return asyncio.run(scenario())


def test_host_and_origin_must_name_the_viewer() -> None:
    """DNS rebinding: a page at evil.example (resolving here) sends Host and Origin evil.example."""
    statuses, _ = _run_live_viewer(
        [
            ("/api/run", {}),
            ("/api/run", {"Host": "localhost:{port}"}),
            ("/api/run", {"Host": "evil.example:{port}"}),
            ("/ws", {"Origin": "http://127.0.0.1:{port}"}),
            ("/ws", {"Origin": "http://localhost:{port}"}),
            ("/ws", {"Origin": "http://evil.example:{port}"}),
            ("/ws", {"Host": "evil.example:{port}", "Origin": "http://evil.example:{port}"}),
            ("/ws", {"Origin": "null"}),
        ]
    )
    assert statuses == [200, 200, 421, 101, 101, 403, 421, 403]


def test_the_names_it_answers_to() -> None:
    loopback = served_names("127.0.0.1")
    assert loopback[0] == "127.0.0.1" and {"localhost", "::1"} <= set(loopback)
    assert served_names("192.0.2.7") == ["192.0.2.7"]  # one address: that address only
    assert host_headers(["192.0.2.7", "::1"], 8000) == {"192.0.2.7:8000", "[::1]:8000"}
    assert "192.0.2.7" in host_headers(["192.0.2.7"], 80)  # a browser leaves out port 80
    every = served_names("0.0.0.0")
    network = [a for a in machine_addresses() if not a.startswith("127.")]
    assert every[0] == (network[0] if network else "127.0.0.1")  # the URL names a real address
    assert "127.0.0.1" in every and "localhost" in every and "evil.example" not in every


def test_off_loopback_it_warns_who_can_reach_it() -> None:
    on_loopback = SimpleNamespace(host="127.0.0.1", port=8000, names=served_names("127.0.0.1"))
    assert exposure_warning(on_loopback, live=True) is None  # type: ignore[arg-type]
    lan = SimpleNamespace(host="192.0.2.7", port=8000, names=["192.0.2.7"])
    text = exposure_warning(lan, live=True)  # type: ignore[arg-type]
    assert text is not None and "192.0.2.7 on TCP port 8000" in text and "Start and Stop" in text
    every = SimpleNamespace(host="0.0.0.0", port=8001, names=served_names("0.0.0.0"))
    text = exposure_warning(every, live=False)  # type: ignore[arg-type]
    assert text is not None and "every interface" in text and "port 8001" in text


def test_error_payloads_carry_no_path() -> None:
    assert error_payload("bad.log: not a log", "/home/someone/runs/bad.log")["source"] == "bad.log"
    payload = load_run(OFFICIAL_LOG).to_json()
    assert payload["source"] == OFFICIAL_LOG.name
    assert payload["error"] and str(OFFICIAL_LOG.parent) not in payload["error"]  # the cut-off end's warning


# --- the command line ---------------------------------------------------------------------


def _view(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ciberrato_gym", "view", *args, "--port", "0"],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)  # fmt: skip


def _trace(tmp_path: Path, header: dict, records: str = "") -> Path:
    path = tmp_path / "runs" / "t.jsonl"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps({"format": "ciberrato-trace/1", **header}) + "\n" + records)
    return path


def _refused(done: subprocess.CompletedProcess, *words: str) -> str:
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    line = done.stderr.strip()
    assert len(line.splitlines()) == 1 and all(w in line for w in words), line
    return line


@pytest.mark.parametrize("content", ["", "\n\n", "<Lab/>", "garbage"])
def test_view_of_a_file_that_is_not_a_run_exits(tmp_path: Path, content: str) -> None:
    """Issue 22: ``view empty.xml`` printed its error and kept serving."""
    path = tmp_path / "empty.xml"
    path.write_text(content)
    _refused(_view(str(path)), "empty.xml")


def test_view_of_a_deeply_nested_trace(tmp_path: Path) -> None:
    path = _trace(tmp_path, {"lab": "rmi-2425/C4-lab.xml", "grid": "rmi-2425/C4-grid.xml"}, "[" * 100_000 + "\n")
    _refused(_view(str(path)), "t.jsonl:2", "nested too deeply")


@pytest.mark.parametrize("lab", ["/etc/hostname", "../../secret-lab.xml", "rmi-2425/../../x.xml", "C:/lab.xml", 7])
def test_view_refuses_a_lab_outside_the_labs_folder(tmp_path: Path, lab: object) -> None:
    (tmp_path / "secret-lab.xml").write_text('<Lab Name="secret" Width="28" Height="14"/>')
    path = _trace(tmp_path, {"lab": lab, "grid": "rmi-2425/C4-grid.xml"}, '{"time": 0, "pose": [1, 1, 0], "cmd": ""}\n')
    line = _refused(_view(str(path)), "t.jsonl", "lab")
    assert str(tmp_path) not in line  # the file's name, not its path


def test_view_refuses_an_unknown_declared_encoding(tmp_path: Path) -> None:
    path = tmp_path / "enc.log"
    path.write_text('<?xml version="1.0" encoding="x-no-such"?>\n<Log></Log>\n')
    _refused(_view(str(path)), "enc.log", "encoding")


def test_replay_of_a_deeply_nested_trace(tmp_path: Path) -> None:
    path = _trace(tmp_path, {"lab": "rmi-2425/C4-lab.xml", "grid": "rmi-2425/C4-grid.xml"}, "[" * 100_000 + "\n")
    done = subprocess.run([sys.executable, "-m", "ciberrato_gym", "replay", str(path)], capture_output=True,
                          text=True, cwd=ROOT, timeout=60)  # fmt: skip
    _refused(done, "nested too deeply")
