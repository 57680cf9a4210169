"""Optuna TPE over the gain actions, with ``--jobs`` processes (and any machines) sharing one study.

The study lives in optuna's own storage: ``--storage`` is an RDB URL (``sqlite:///file.db``,
``postgresql://…``) or ``journal:///path/file.log`` for a ``JournalStorage`` file; without it, the
journal ``DIR/optuna.log``. Trial number *n* is evaluation index *n* (its episodes are fixed by
(seed, n)), the first trial of a new study is the hand gains, and a worker stops when the study
holds ``budget / episodes_per_eval`` trials that are complete, running or waiting. Each worker
appends its own trials to ``DIR/evaluations.jsonl``; trials of other machines are added to it
when the run finishes. A rerun loads the study, marks this run's trials left RUNNING by the
stopped run as FAIL (their numbers are then never logged) and continues to the budget.
"""

from __future__ import annotations

import fcntl
import os
import socket
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .config import RunConfig, evaluate_action, record
from .distributed import spawn_workers, stops_held
from .gains import GAIN_NAMES, HAND_ACTION
from .log import RunLog

JOURNAL_PREFIX = "journal://"
LIVE = ("COMPLETE", "RUNNING", "WAITING")


def trial_params(action: Any) -> dict[str, float]:
    """Optuna's parameter names and values for an action (``a_kp`` …)."""
    return {f"a_{n}": float(a) for n, a in zip(GAIN_NAMES, action)}


def trial_action(params: dict[str, float]) -> list[float]:
    return [params[f"a_{n}"] for n in GAIN_NAMES]


def make_storage(url: str) -> Any:
    """An optuna storage for an RDB URL or ``journal:///path/file.log``."""
    import optuna
    from optuna.storages.journal import JournalFileBackend

    if url.startswith(JOURNAL_PREFIX):
        path = Path(url[len(JOURNAL_PREFIX) :])
        path.parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(JournalFileBackend(str(path)))
    return optuna.storages.RDBStorage(url)


def storage_url(cfg: RunConfig) -> str:
    return cfg.storage or f"{JOURNAL_PREFIX}{(cfg.out / 'optuna.log').resolve()}"


def run_id(cfg: RunConfig) -> str:
    """Names this run's trials in a shared study: the host and the --out folder."""
    return f"{socket.gethostname()}:{cfg.out.resolve()}"


def _load_study(cfg: RunConfig, worker: int) -> Any:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # Each worker has its own sampler seed, or parallel workers would propose the same points.
    sampler = optuna.samplers.TPESampler(seed=cfg.seed * 1000 + worker)
    return optuna.load_study(study_name=cfg.study, storage=make_storage(storage_url(cfg)), sampler=sampler)


def prepare_study(cfg: RunConfig) -> None:
    """Create the study (hand gains enqueued first) or fail this run's trials a stopped run left RUNNING."""
    import optuna
    from optuna.trial import TrialState

    study = optuna.create_study(
        study_name=cfg.study, storage=make_storage(storage_url(cfg)), direction="maximize", load_if_exists=True
    )
    trials = study.get_trials(deepcopy=False)
    if not trials:
        study.enqueue_trial(trial_params(HAND_ACTION))
    for t in trials:
        if t.state == TrialState.RUNNING and t.user_attrs.get("run") == run_id(cfg):
            study.tell(t.number, state=TrialState.FAIL)


def _live_trials(study: Any) -> int:
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=tuple(TrialState[s] for s in LIVE)))


@contextmanager
def _machine_lock(cfg: RunConfig):
    """Serialises count-then-ask between this machine's workers so they do not overshoot the budget."""
    with (cfg.out / "optuna.lock").open("w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _ask(cfg: RunConfig, study: Any) -> Any | None:
    from optuna.distributions import FloatDistribution

    with _machine_lock(cfg), stops_held():  # the trial is labelled with this run before a stop lands
        if _live_trials(study) >= cfg.evaluations:
            return None
        trial = study.ask({name: FloatDistribution(-1.0, 1.0) for name in trial_params(HAND_ACTION)})
        trial.set_user_attr("run", run_id(cfg))
        trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
        return trial


def optimize(cfg: RunConfig, worker: int) -> None:
    """One worker: ask, evaluate, tell and log until the study is at the budget."""
    study, log = _load_study(cfg, worker), RunLog(cfg.out, cfg.method)
    with tqdm(desc=f"{cfg.method}[{worker}]", unit="trial", position=worker, leave=False) as bar:
        while (trial := _ask(cfg, study)) is not None:
            result = evaluate_action(cfg, trial.number, trial_action(trial.params))
            trial.set_user_attr("episodes", result["episodes"])
            trial.set_user_attr("wall_s", result["wall_s"])
            study.tell(trial, result["reward"])
            log.append(result)
            bar.update()


def _worker(cfg: RunConfig, worker: int) -> None:
    """A worker process: :func:`optimize`, ending quietly on Ctrl-C (the main process reports it)."""
    try:
        optimize(cfg, worker)
    except KeyboardInterrupt:
        raise SystemExit(130) from None


def sync_log(cfg: RunConfig) -> None:
    """Add complete trials of the study missing from the log (those of other machines)."""
    from optuna.trial import TrialState

    study, log = _load_study(cfg, 0), RunLog(cfg.out, cfg.method)
    done = log.done()
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if t.number not in done and "episodes" in t.user_attrs:
            log.append(
                record(t.number, trial_action(t.params), t.value, t.user_attrs["episodes"], t.user_attrs.get("wall_s"))
            )


def run_optuna(cfg: RunConfig) -> dict[str, Any]:
    prepare_study(cfg)
    if cfg.workers <= 1:
        optimize(cfg, 0)
    else:
        # Fresh processes, each with its own storage connection (connections must not be forked).
        failed = spawn_workers(_worker, [(cfg, w) for w in range(cfg.workers)])
        if failed:
            raise RuntimeError(f"optuna workers exited with codes {failed}")
    sync_log(cfg)
    return {"storage": storage_url(cfg).split("@")[-1], "study": cfg.study}  # no credentials in best.json
