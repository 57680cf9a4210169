"""The browser viewer in a real headless Chromium (Debian's ``chromium`` and ``chromium-driver``,
driven by Selenium): replay pages of an official log, a ``serve --log`` log and a bad file, the
header's cycle count and the labels on a start cell, a live page whose Start button starts a
``serve`` run, and a live page attached to a simulator that has no robot.

Poses expected on the page are read from the log text (test_web_readers.logged_entries); the
page's state is read back from ``window.ciberrato``. One browser serves every test.
"""

from __future__ import annotations

import itertools
import math
import os
import re
import shutil
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from clients.croblink_like import CRobLink
from clients.harness import c4_config, serving
from conftest import SHARED_DIR
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from test_web_live import FakeSimulator
from test_web_readers import OFFICIAL_LOG, logged_entries, serve_log

from ciberrato_gym.web import live
from ciberrato_gym.web.app import BackgroundViewer, attach_background, error_payload, make_app
from ciberrato_gym.web.runs import load_run

WAIT_S = 10.0


def _binary(env: str, *names: str) -> str:
    for name in (os.environ.get(env), *names):
        if name and shutil.which(name):
            return shutil.which(name)  # type: ignore[return-value]
    pytest.fail(f"browser tests need {names[0]}: apt-get install -y chromium chromium-driver (docs/web.md)")


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    options = webdriver.ChromeOptions()
    options.binary_location = _binary("CHROMIUM", "chromium", "chromium-browser", "google-chrome")
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu", "--window-size=1280,800"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(_binary("CHROMEDRIVER", "chromedriver")), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def wait_for(predicate: Callable[[], Any], what: str, timeout: float = WAIT_S) -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    pytest.fail(f"timed out waiting for {what}")


def page_state(driver: Any) -> dict[str, Any]:
    return driver.execute_script("const v = window.ciberrato; return v ? {ready: v.ready, time: v.state.time, "
                                 "robots: v.state.robots, error: v.error, status: v.status} : {};")  # fmt: skip


@pytest.fixture
def replay(browser: Any) -> Iterator[Callable[[dict[str, Any]], Any]]:
    viewers: list[BackgroundViewer] = []

    def open_page(payload: dict[str, Any]) -> Any:
        viewer = BackgroundViewer(make_app(replay=payload))
        viewers.append(viewer)
        browser.get(viewer.start())
        return browser

    yield open_page
    for viewer in viewers:
        viewer.close()


def move_slider(driver: Any, cycle: int) -> None:
    """Set the timeline slider as a user's drag does: a new value, then an input event."""
    slider = driver.find_element(By.ID, "slider")
    driver.execute_script(
        "arguments[0].value = arguments[1]; arguments[0].dispatchEvent(new Event('input'));", slider, cycle
    )


def test_replay_of_the_official_log_shows_lab_robot_and_follows_the_slider(replay: Callable) -> None:
    driver = replay(load_run(OFFICIAL_LOG).to_json())
    wait_for(lambda: page_state(driver).get("ready"), "the first frame")
    assert driver.find_element(By.ID, "title").text == "RMI-2425 C4 Lab"
    assert [r["name"] for r in page_state(driver)["robots"]] == ["ref"]
    assert driver.find_element(By.CSS_SELECTOR, "#scores tbody td.name").text == "ref"
    # the truncated end of the example log is announced on the page, not hidden
    assert driver.find_element(By.ID, "error").is_displayed()
    logged = logged_entries(OFFICIAL_LOG)
    for cycle in (25, 48, 0):
        move_slider(driver, cycle)
        state = page_state(driver)
        robot = state["robots"][0]
        assert state["time"] == cycle
        assert (robot["x"], robot["y"], robot["dir"]) == logged[cycle][3:6]
        assert driver.find_element(By.ID, "time").text == str(cycle)


def test_replay_plays(replay: Callable) -> None:
    driver = replay(load_run(OFFICIAL_LOG).to_json())
    wait_for(lambda: page_state(driver).get("ready"), "the first frame")
    driver.find_element(By.ID, "speed").send_keys("30")
    driver.find_element(By.ID, "play").click()
    wait_for(lambda: page_state(driver)["time"] >= 20, "playback to advance")


def test_replay_of_a_serve_log(replay: Callable, tmp_path: Path) -> None:
    log = serve_log(tmp_path)
    driver = replay(load_run(log).to_json())
    wait_for(lambda: page_state(driver).get("ready"), "the first frame")
    assert driver.find_element(By.ID, "title").text == "RMI-2425 C4 Lab"
    assert not driver.find_element(By.ID, "error").is_displayed()  # a complete log: no warning
    logged = logged_entries(log)
    last = max(logged)
    move_slider(driver, last)
    robot = page_state(driver)["robots"][0]
    assert robot["name"] == "curver" and (robot["x"], robot["y"], robot["dir"]) == logged[last][3:6]


def test_a_bad_file_gives_a_visible_error(replay: Callable) -> None:
    driver = replay(error_payload("bad.log: not a CiberRato log", "bad.log"))
    box = wait_for(lambda: driver.find_element(By.ID, "error").is_displayed(), "the error message")
    assert box
    assert "not a CiberRato log" in driver.find_element(By.ID, "error").text


def test_live_page_start_button_starts_a_serve_run(browser: Any, tmp_path: Path) -> None:
    with serving(c4_config(tmp_path)) as (server, _):
        robot = CRobLink("live-bot", 1, port=server.port)
        viewer = attach_background("127.0.0.1", server.port, 0)
        try:
            browser.get(viewer.viewer.url)
            title = browser.find_element(By.ID, "title")
            wait_for(lambda: page_state(browser).get("robots") and title.text == "RMI-2425 C4 Lab", "the live scene")
            time.sleep(0.3)
            assert page_state(browser)["time"] == 0  # realtime and not started: the clock stands
            browser.find_element(By.ID, "start").click()
            wait_for(lambda: page_state(browser)["time"] >= 5, "the run's time to advance")
            assert page_state(browser)["robots"][0]["name"] == "live-bot"
        finally:
            viewer.close()
            robot.close()


# --- issue 22 and 24: the header, the labels, a quiet simulator -------------------------------


def test_the_header_counts_cycles_as_the_clock_does(replay: Callable) -> None:
    """§10: a log has entries from Time 0 to SimTime, SimTime + 1 of them, for SimTime cycles."""
    path = SHARED_DIR / "reference-logs" / "pc-c4-2425-m0.log"
    times = sorted(logged_entries(path))
    sim_time = int(re.search(r'SimTime="(\d+)"', path.read_text()).group(1))
    assert times[0] == 0 and times[-1] == sim_time and len(times) == sim_time + 1
    driver = replay(load_run(path).to_json())
    wait_for(lambda: page_state(driver).get("ready"), "the first frame")
    assert driver.find_element(By.ID, "status").text == f"{sim_time} cycles"
    assert driver.find_element(By.ID, "simtime").text == str(sim_time)
    move_slider(driver, sim_time)
    assert driver.find_element(By.ID, "time").text == str(sim_time)
    assert driver.find_element(By.ID, "remaining").text == "0 cycles remaining"


def test_a_log_cut_short_says_how_many_cycles_of_simtime(replay: Callable) -> None:
    driver = replay(load_run(OFFICIAL_LOG).to_json())
    wait_for(lambda: page_state(driver).get("ready"), "the first frame")
    last = max(logged_entries(OFFICIAL_LOG))
    sim_time = driver.find_element(By.ID, "simtime").text
    assert driver.find_element(By.ID, "status").text == f"{last} of {sim_time} cycles"


def test_no_label_overlaps_a_robot_on_its_start_cell(replay: Callable) -> None:
    """Issue 22: at cycle 0 the start cell's S1 (and, in C4, the home target's T0 and the beacon's
    B0 label, which stand on the same cell) were drawn over the robot."""
    path = SHARED_DIR / "reference-logs" / "pc-c4-2425-m0.log"
    driver = replay(load_run(path).to_json())
    wait_for(lambda: page_state(driver).get("ready"), "the first frame")
    found = driver.execute_script(
        "const v = window.ciberrato, r = v.state.robots[0], c = v.toPixels(r.x, r.y);"
        "return {labels: v.labels, u: c[0], v: c[1], radius: v.robotRadiusPx()};"
    )
    names = [label["text"] for label in found["labels"]]
    assert "S1" in names and "T0" in names and any(n.startswith("B0") for n in names)
    for label in found["labels"]:
        if label["text"] == "1":  # the robot's own Id, drawn above it
            continue
        # the nearest point of the label's box to the robot's centre lies outside its disc
        dx = max(label["x0"] - found["u"], 0, found["u"] - label["x1"])
        dy = max(label["y0"] - found["v"], 0, found["v"] - label["y1"])
        assert math.hypot(dx, dy) > found["radius"], label
    boxes = [lb for lb in found["labels"] if lb["text"] in ("S1", "T0") or lb["text"].startswith("B0")]
    for a, b in itertools.combinations(boxes, 2):
        assert a["x1"] <= b["x0"] or b["x1"] <= a["x0"] or a["y1"] <= b["y0"] or b["y1"] <= a["y0"], (a, b)


@pytest.fixture
def quiet_simulator(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeSimulator]:
    """A simulator with no robot (it sends viewers nothing), answering in a thread."""
    monkeypatch.setattr(live, "PROBE_S", 0.2)
    monkeypatch.setattr(live, "LOST_S", 1.5)
    sim, stop = FakeSimulator(), threading.Event()

    def pump() -> None:
        while not stop.is_set():
            sim.pump()
            time.sleep(0.01)

    thread = threading.Thread(target=pump, daemon=True)
    thread.start()
    try:
        yield sim
    finally:
        stop.set()
        thread.join(5)
        sim.close()


def test_live_page_stays_attached_to_a_simulator_with_no_robot(browser: Any, quiet_simulator: FakeSimulator) -> None:
    """Issue 24: with no robot the page re-registered every 3 s until the server's viewer slots
    ran out, and its Start then failed. Now it stays on one link, and Start reaches the simulator."""
    viewer = attach_background("127.0.0.1", quiet_simulator.port, 0)
    try:
        browser.get(viewer.viewer.url)
        wait_for(lambda: browser.find_element(By.ID, "title").text == "fake", "the live scene")
        time.sleep(2 * live.LOST_S)
        assert len(quiet_simulator.views) == 1
        status = browser.find_element(By.ID, "status")
        assert "attached" in status.text and status.get_attribute("class") == "ok"
        browser.find_element(By.ID, "start").click()
        wait_for(lambda: b"<Start/>" in quiet_simulator.commands, "Start at the simulator")
    finally:
        viewer.close()
