"""Execute every notebook headless (jupytext → nbformat → nbclient, a python3 kernel, via
``notebooks/_execute.py``) with small budgets (``CIBERRATO_NB_FAST=1``) and check that each writes
its figures as non-empty PNGs.

Figures go to a temporary folder (``CIBERRATO_NB_FIGURES``), not to ``notebooks/figures``.
Needs the ``notebooks`` extra: matplotlib, nbclient, nbformat, jupytext, ipykernel.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

for module in ("jupytext", "nbclient", "nbformat", "ipykernel", "matplotlib"):
    pytest.importorskip(module)

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
_spec = importlib.util.spec_from_file_location("notebooks_execute", NOTEBOOKS / "_execute.py")
runner = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(runner)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
HAVE_RL = (NOTEBOOKS.parent / "baselines" / "rl" / "log.py").is_file()  # else gain_tuning only says so

FIGURES = {
    "gps_vs_model": ["position_xy", "position_trajectories", "position_error", "recalibration_effect"],
    "heading_filter": ["heading_vs_time", "heading_error_hist", "heading_west", "heading_spin"],
    "exploration": ["exploration_snapshots", "exploration_scores", "exploration_final", "exploration_frame"],
    "gain_tuning": ["gain_tuning_best_so_far", "gain_tuning_heldout"] if HAVE_RL else [],
    "record_video": ["video_stills"],
}


def test_every_notebook_is_listed():
    assert runner.names() == sorted(FIGURES)


def test_an_unknown_notebook_is_one_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        runner.main(["nosuch"])
    assert exit_.value.code == 2 and "no notebook nosuch" in capsys.readouterr().err


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_notebook_runs_and_writes_its_figures(name, tmp_path, monkeypatch, capsys):
    """``python notebooks/_execute.py NAME --fast``, as docs/notebooks.md runs it; it prints each figure's path."""
    monkeypatch.setenv("CIBERRATO_NB_FAST", "1")
    monkeypatch.setenv("CIBERRATO_NB_FIGURES", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    assert runner.main([name, "--fast"]) == 0
    printed = capsys.readouterr().out.split()
    for figure in FIGURES[name]:
        png = tmp_path / f"{figure}.png"
        assert png.is_file(), f"{name} did not write {png.name}"
        assert str(png) in printed, f"the executor did not say where {png.name} went"
        data = png.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000, f"{png.name} is not a real figure"
    if name == "record_video":
        moviepy = importlib.util.find_spec("moviepy") is not None
        videos = list((tmp_path / "video").glob("*.mp4")) if moviepy else [tmp_path / "classical-c4.gif"]
        assert videos and all(v.is_file() and v.stat().st_size > 1000 for v in videos)


def test_incremental_trail_matches_a_fresh_render():
    """The renderer draws only a growing trail's new segments: frames equal a from-scratch render."""
    import numpy as np

    from ciberrato_gym.envs.ciberrato_env import CiberRatoEnv
    from ciberrato_gym.envs.rendering import Renderer

    env = CiberRatoEnv(render_mode="rgb_array")
    # The second episode, rendered only at its end, has a longer trail than the one drawn last.
    for seed, action, steps, every in ((0, [0.6, 0.8], 40, 7), (1, [0.9, 0.5], 80, 80)):
        env.reset(seed=seed)
        for t in range(1, steps + 1):
            env.step(np.array(action, np.float32))
            if t % every == 0 or t == steps:
                frame = env.render()
        assert np.array_equal(frame, Renderer(env.sim).render(env.trail, env.ghost))
    env.close()
