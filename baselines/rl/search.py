"""Black-box search over the gain actions with a process pool: random search and CMA-ES.

Both evaluate the hand gains first (index 0). Random search draws candidate ``i`` uniformly in
[-1, 1]⁸ from a generator seeded by (seed, i), so a rerun skips the logged indices and evaluates
exactly the missing ones. CMA-ES (``cma``, started at the hand action with σ₀ = 0.3) pickles its
state, the numpy RNG state and the generation being evaluated to ``cma_state.pkl`` after every
``ask`` and ``tell``; a rerun evaluates the generation's missing members, then carries on.
"""

from __future__ import annotations

import pickle
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from .config import RunConfig, evaluate_action, ignore_sigint
from .gains import GAIN_NAMES, HAND_ACTION, action_to_gains, gains_to_dict
from .log import RunLog

CMA_SIGMA0 = 0.3
CMA_STATE = "cma_state.pkl"


def evaluate_batch(cfg: RunConfig, log: RunLog, jobs: Iterable[tuple[int, Any]], bar: tqdm) -> None:
    """Evaluate (index, action) jobs in ``cfg.workers`` processes, logging each as it completes."""
    jobs = list(jobs)
    if cfg.workers <= 1:
        for index, action in jobs:
            log.append(evaluate_action(cfg, index, action))
            bar.update(cfg.episodes_per_eval)
        return
    with ProcessPoolExecutor(cfg.workers, initializer=ignore_sigint) as pool:
        futures = [pool.submit(evaluate_action, cfg, index, action) for index, action in jobs]
        try:
            for future in as_completed(futures):
                log.append(future.result())
                bar.update(cfg.episodes_per_eval)
        except KeyboardInterrupt:  # Ctrl-C: stop now; the evaluations still running were not logged, drop them
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def progress(cfg: RunConfig, log: RunLog) -> tqdm:
    return tqdm(total=cfg.evaluations * cfg.episodes_per_eval, initial=log.episodes_done(), desc=cfg.method, unit="ep")


def random_action(seed: int, index: int) -> np.ndarray:
    """Candidate ``index`` of random search: the hand gains first, then uniform in [-1, 1]⁸."""
    if index == 0:
        return HAND_ACTION.copy()
    return np.random.default_rng([seed, index]).uniform(-1.0, 1.0, len(GAIN_NAMES))


def run_random(cfg: RunConfig) -> dict[str, Any]:
    log = RunLog(cfg.out, cfg.method)
    done = log.done()
    jobs = [(i, random_action(cfg.seed, i)) for i in range(cfg.evaluations) if i not in done]
    with progress(cfg, log) as bar:
        evaluate_batch(cfg, log, jobs, bar)
    return {}


def _new_cma(cfg: RunConfig) -> dict[str, Any]:
    import cma

    # cma's seed 0 means "from the clock": shift by one so every --seed is reproducible.
    options = {"bounds": [-1.0, 1.0], "seed": cfg.seed + 1, "verbose": -9}
    es = cma.CMAEvolutionStrategy(HAND_ACTION.tolist(), CMA_SIGMA0, options)
    return {"es": es, "pending": [(0, HAND_ACTION.tolist())], "next": 1, "numpy": np.random.get_state()}


def _load_cma(path: Path, cfg: RunConfig) -> dict[str, Any]:
    if path.exists():
        with path.open("rb") as f:
            return pickle.load(f)
    return _new_cma(cfg)


def _save_cma(path: Path, state: dict[str, Any]) -> None:
    state["numpy"] = np.random.get_state()  # cma samples from numpy's global RNG
    tmp = path.with_suffix(".tmp")
    with tmp.open("wb") as f:
        pickle.dump(state, f)
    tmp.replace(path)


def _ask(state: dict[str, Any]) -> None:
    xs = state["es"].ask()
    state["pending"] = [(state["next"] + k, list(map(float, x))) for k, x in enumerate(xs)]
    state["next"] += len(xs)


def run_cma(cfg: RunConfig) -> dict[str, Any]:
    """CMA-ES generations until the budget; the hand gains are evaluated alone as index 0 (not told)."""
    log, path = RunLog(cfg.out, cfg.method), cfg.out / CMA_STATE
    state = _load_cma(path, cfg)
    np.random.set_state(state["numpy"])
    with progress(cfg, log) as bar:
        while True:
            done = log.done()
            pending = [(i, x) for i, x in state["pending"] if i < cfg.evaluations]
            evaluate_batch(cfg, log, [(i, x) for i, x in pending if i not in done], bar)
            if len(pending) < len(state["pending"]):
                break  # the budget ends inside this generation: leave it pending for a longer rerun
            _tell(state, log)
            if state["next"] >= cfg.evaluations:
                _save_cma(path, state)
                break
            _ask(state)
            _save_cma(path, state)
    es = state["es"]
    mean = np.clip(es.result.xfavorite, -1.0, 1.0)  # the distribution mean, in bounds
    return {"cma_mean_gains": gains_to_dict(action_to_gains(mean)), "cma_sigma": float(es.sigma)}


def _tell(state: dict[str, Any], log: RunLog) -> None:
    """Tell CMA-ES the rewards of the pending generation (index 0, the hand gains, is only logged)."""
    pending = [(i, x) for i, x in state["pending"] if i != 0]
    if pending:
        rewards = {r["index"]: r["reward"] for r in log.records()}
        state["es"].tell([x for _, x in pending], [-rewards[i] for i, _ in pending])
    # The state on disk is still the one from before this tell, so a crash here just tells again.
    state["pending"] = []
