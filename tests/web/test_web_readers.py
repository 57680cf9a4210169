"""The browser viewer's run readers and its live Viewer link, without a browser (spec §9.5, §10).

Expected poses, scores and names come from the log text itself (a regular expression over the
official simulator's files), the reference-logs README and the trace records, never from the
readers under test.
"""

from __future__ import annotations

import asyncio
import json
import re
import subprocess
import sys
import time
import urllib.request
from dataclasses import replace
from pathlib import Path

import pytest
from clients.croblink_like import CRobLink
from clients.harness import c4_config, serving
from conftest import SHARED_DIR, file_id, shared_files

from ciberrato_gym.formats import FormatError
from ciberrato_gym.web.live import LiveHub, parse_target
from ciberrato_gym.web.runs import load_run

ROOT = Path(__file__).resolve().parents[2]
OFFICIAL_LOG = SHARED_DIR / "reference-outputs" / "rmi-2425-C4-short.log"
ENTRY = re.compile(r'<LogInfo Time="(\d+)">\s*<Robot Name="([^"]*)" Id="(\d+)" State="(\w+)">\s*<Pos X="([^"]+)" '
                   r'Y="([^"]+)" Dir="([^"]+)"/>\s*<Scores Score="(\d+)"')  # fmt: skip


def logged_entries(path: Path) -> dict[int, tuple]:
    """Cycle -> (name, id, state, x, y, dir, unsigned score) straight from the log text."""
    out = {}
    for m in ENTRY.finditer(path.read_text()):
        t, name, rid, state, x, y, d, score = m.groups()
        out[int(t)] = (name, int(rid), state, float(x), float(y), float(d), int(score))
    return out


def serve_log(tmp_path: Path, sim_time: int = 80) -> Path:
    """A log written by the server (``serve --log``): a robot curving for ``sim_time`` cycles."""
    log = tmp_path / "serve.log"
    cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, log_path=str(log))
    cfg = replace(cfg, params=cfg.params.replace(sim_time=sim_time))
    with serving(cfg) as (server, thread):
        client = CRobLink("curver", 1, port=server.port)
        try:
            while thread.is_alive():
                client.readSensors()
                client.driveMotors(0.1, 0.06)
        except TimeoutError:
            pass
        thread.join(10)
        client.close()
    return log


@pytest.mark.parametrize("path", [OFFICIAL_LOG, *shared_files("reference-logs/*.log")], ids=file_id)
def test_official_logs_read_cycle_by_cycle(path: Path) -> None:
    run = load_run(path)
    expected = logged_entries(path)
    assert [f["t"] for f in run.frames] == sorted(expected)
    lab_name = re.search(r'<Lab Name="([^"]*)"', path.read_text()).group(1)
    assert run.lab.name == lab_name
    for frame in run.frames:
        name, rid, state, x, y, d, _ = expected[frame["t"]]
        robot = frame["robots"][0]
        assert (robot["name"], robot["id"], robot["state"]) == (name, rid, state)
        assert (robot["x"], robot["y"], robot["dir"]) == (x, y, d)
        assert len(robot["ir"]) == 4 and robot["leds"] is not None


def test_the_official_example_log_is_cut_short_and_says_so() -> None:
    # The example log stops inside its last entry (no </Robot></LogInfo></Log>): every cycle it
    # has, 0..61, is shown, and the run carries a message naming the missing end.
    run = load_run(OFFICIAL_LOG)
    assert [f["t"] for f in run.frames] == list(range(62))
    assert "</Log>" in run.error
    assert run.frames[-1]["robots"][0]["state"] == "Finished"  # the script's Finish at cycle 59
    assert run.frames[-1]["robots"][0]["leds"][0] is True  # EndLed


def test_unsigned_log_scores_are_shown_signed() -> None:
    # reference-logs/README.md: in scoring 3, -100 is logged as 4294967196
    path = SHARED_DIR / "reference-logs" / "pc-c3-2425-m3.log"
    expected = logged_entries(path)
    run = load_run(path)
    negative = [f for f in run.frames if expected[f["t"]][6] == 4294967196]
    assert negative, "the reference log has the -100 score"
    assert all(f["robots"][0]["score"] == -100 for f in negative)


def test_a_serve_log_is_read_whole(tmp_path: Path) -> None:
    log = serve_log(tmp_path)
    run = load_run(log)
    expected = logged_entries(log)
    assert run.error is None
    assert [f["t"] for f in run.frames] == sorted(expected) and len(run.frames) > 50
    assert run.sim_time == 80 and run.lab.name == "RMI-2425 C4 Lab"
    for frame in run.frames:
        r = frame["robots"][0]
        assert (r["x"], r["y"], r["dir"]) == expected[frame["t"]][3:6]


def test_a_log_cut_in_the_middle_keeps_the_cycles_before_the_cut(tmp_path: Path) -> None:
    text = (SHARED_DIR / "reference-logs" / "rs-c2-2425-m0.log").read_text()
    cut = text.index('<LogInfo Time="300">') + 40  # inside entry 300
    (tmp_path / "cut.log").write_text(text[:cut])
    run = load_run(tmp_path / "cut.log")
    assert [f["t"] for f in run.frames] == list(range(300))
    assert "truncated" in run.error and "299" in run.error


@pytest.mark.parametrize(
    ("content", "message"),
    [("", "empty"), ("<Lab/>", "expected <Log>"), ("<Log><Parameters/>", "<Lab>"), ("garbage", "well-formed")],
)
def test_what_is_not_a_run_is_refused_by_name(tmp_path: Path, content: str, message: str) -> None:
    path = tmp_path / "bad.log"
    path.write_text(content)
    with pytest.raises(FormatError, match=re.escape(message)):
        load_run(path)


def test_a_trace_replays_its_records(shared_dir: Path) -> None:
    path = shared_dir / "reference-traces" / "c4-2425_s1_nonoise.jsonl"
    records = [json.loads(line) for line in path.read_text().splitlines()[1:]]
    run = load_run(path)
    assert run.lab.name == "RMI-2425 C4 Lab" and run.kind == "trace"
    for rec, frame in zip(records, run.frames):
        r = frame["robots"][0]
        assert frame["t"] == rec["time"] and [r["x"], r["y"], r["dir"]] == rec["pose"]
        assert r["ir"] == rec["measures"]["ir"] and r["collisions"] == rec["collisions"]
    assert [run.frames[-1]["robots"][0][k] for k in ("x", "y", "dir")] == records[-1]["next_pose"]


def test_a_trace_live_score_is_its_next_score(shared_dir: Path) -> None:
    path = shared_dir / "reference-traces" / "c1-2324_lfs7a_nonoise.jsonl"
    records = [json.loads(line) for line in path.read_text().splitlines()[1:]]
    frames = load_run(path).frames
    assert [f["robots"][0]["score"] for f in frames[1:]] == [rec["next_score"] for rec in records]


# --- the command line ---------------------------------------------------------------------


def _view(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ciberrato_gym", "view", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=60)  # fmt: skip


@pytest.mark.parametrize(
    "args",
    [
        ("missing.log",),
        (".",),
        ("--live", "x:99999"),
        ("--live", "nosuchhost.invalid:6000"),
        (),
        (str(OFFICIAL_LOG), "--live", "6000"),
    ],
)
def test_view_refuses_in_one_line(args: tuple[str, ...]) -> None:
    done = _view(*args)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


def test_view_prints_the_url_first() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "ciberrato_gym", "view", str(OFFICIAL_LOG), "--port", "0"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        first = proc.stdout.readline().strip()
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/", first)
    finally:
        proc.kill()
        proc.wait(10)


def test_parse_target() -> None:
    assert parse_target("6000") == ("127.0.0.1", 6000)
    assert parse_target("example.org:6001") == ("example.org", 6001)
    assert parse_target("[::1]:6002") == ("::1", 6002)
    with pytest.raises(ValueError, match="port"):
        parse_target("host:port")


# --- the live Viewer link -------------------------------------------------------------------


def test_live_hub_attaches_as_a_viewer_and_starts_the_run(tmp_path: Path) -> None:
    """Registration, LabReq/GridReq, per-cycle robot states and Start over real UDP (§9.5)."""
    with serving(c4_config(tmp_path)) as (server, _):
        robot = CRobLink("still", 1, port=server.port)

        async def scenario() -> LiveHub:
            hub = LiveHub("127.0.0.1", server.port)
            await hub.start()
            try:
                for _ in range(200):
                    if hub.lab is not None and hub.grid is not None and hub.robots:
                        break
                    await asyncio.sleep(0.02)
                assert hub.command("start") is None
                for _ in range(200):
                    if hub.time >= 3:
                        break
                    await asyncio.sleep(0.02)
            finally:
                hub.close()
            return hub

        hub = asyncio.run(scenario())
        robot.close()
    assert hub.lab["name"] == "RMI-2425 C4 Lab" and hub.grid == [{"x": 3.0, "y": 11.0, "dir": 0.0}]
    assert hub.time >= 3 and hub.robots[1]["name"] == "still"
    assert hub.trails[1][0] == [3.0, 11.0]  # the C4 grid's start slot


def test_serve_web_serves_the_live_page() -> None:
    """``serve --web`` attaches a live viewer to itself once it listens (any free ports here)."""
    cmd = [sys.executable, "-m", "ciberrato_gym", "serve", "--port", "0", "--web", "0", "--max-seconds", "30"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        found = None
        for _ in range(10):  # the server's own lines may come first, in any order under load
            found = re.search(r"viewer at (http://127\.0\.0\.1:\d+/)", proc.stderr.readline())
            if found:
                break
        assert found, "serve --web did not print the viewer's URL"
        url = found.group(1)
        end = time.monotonic() + 10
        while time.monotonic() < end:
            with urllib.request.urlopen(url + "api/run", timeout=5) as resp:
                run = json.load(resp)
            if run["scene"] is not None:
                break
            time.sleep(0.1)
        assert run["mode"] == "live" and run["scene"]["lab"]["name"] == "RMI-2425 C4 Lab"
        assert run["scene"]["simTime"] == 5000  # the C4 preset's SimTime
    finally:
        proc.kill()  # however the server ends, its viewer process follows
        proc.wait(10)
    end = time.monotonic() + 10
    while time.monotonic() < end:
        try:
            urllib.request.urlopen(url, timeout=1).close()
        except OSError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("the viewer process outlived its server")


def test_without_the_web_extra_view_names_it() -> None:
    code = "import sys; sys.modules['aiohttp'] = None; from ciberrato_gym.web.cli import main; sys.exit(main(['a']))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip().endswith('needs the web extra: pip install -e ".[web]" (in the ciberrato-gym checkout)')
