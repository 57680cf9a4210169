# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Gain tuning: best-so-far per method at equal budget
#
# ``python -m baselines.rl.tune --method random|cma|optuna|ppo --budget N --out DIR`` logs one JSON
# line per evaluated gain set to ``DIR/evaluations.jsonl`` (its ``reward`` is the mean episode
# reward, higher is better; ``n_episodes`` the C4 episodes it cost). The campaign's runs live in
# ``baselines/rl/results/<method>/``. If there are none, this notebook runs a tiny campaign into a
# temporary folder (a handful of episodes per method: only to show the plot, not a result). If
# ``baselines.rl`` cannot be imported it says so and plots nothing.

# %%
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
from _common import FAST, ROOT, budget, save

RESULTS = ROOT / "baselines" / "rl" / "results"
try:
    from baselines.rl.log import BEST, EVALUATIONS, RunLog, best_so_far
except ImportError as err:
    RunLog = None
    print(f"baselines.rl is not importable ({err}): nothing to plot")


def load_runs(base):
    """Every run folder below ``base`` (``cma``, ``seed1/cma`` …): its records and whether it is complete.

    A run is complete once the CLI wrote its ``best.json`` and the logged episodes cover its budget.
    """
    runs = {}
    for path in sorted(base.glob(f"**/{EVALUATIONS}")):
        records = RunLog(path.parent, path.parent.name).records()
        if not records:
            continue
        best = path.parent / BEST
        summary = json.loads(best.read_text(encoding="utf-8")) if best.exists() else None
        episodes = sum(r["n_episodes"] for r in records)
        complete = summary is not None and episodes >= summary.get("budget", episodes)
        runs[path.parent.relative_to(base).as_posix()] = {"records": records, "complete": complete}
    return runs


# %%
runs = {}  # run folder: {"records", "complete"}
if RunLog is not None:
    runs = load_runs(RESULTS)
    source = f"campaign results in {RESULTS.relative_to(ROOT)}"
    if not runs:
        tmp = Path(tempfile.mkdtemp(prefix="ciberrato-tune-"))
        source = f"a tiny demonstration campaign in {tmp} (no campaign results found)"
        for method in ("random", "cma"):
            cmd = [sys.executable, "-m", "baselines.rl.tune", "--method", method, "--budget", str(budget(6, 2))]
            cmd += ["--jobs", "1" if FAST else "2", "--seed", "0", "--out", str(tmp / method)]
            done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            print("$", " ".join(cmd[1:]), "->", done.returncode)
            if done.returncode != 0:
                print(done.stderr[-2000:])
        runs = load_runs(tmp)
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{len(runs)} run(s) from {source}:")
    for name, run in runs.items():
        print(f"  {name:<20} {len(run['records'])} evaluations{'' if run['complete'] else ' (in progress)'}")

# %% [markdown]
# Runs are labelled by their folder; runs of one method share a colour (later seeds dashed). The
# x axis counts episodes, so runs with different ``--episodes-per-eval`` are compared at equal
# cost: the equal budget is the smallest total among the complete runs. A run that scores each
# gain set on fewer episodes takes its maximum over noisier rewards, so its curve is optimistic.
# The held-out comparison below is the real check.

# %%
if RunLog is not None:
    fig, ax = plt.subplots(figsize=(10, 5))
    if runs:
        curves = {name: best_so_far(run["records"]) for name, run in runs.items()}
        complete = [curves[name][0][-1] for name, run in runs.items() if run["complete"]]
        equal = min(complete or [xs[-1] for xs, _ in curves.values()])
        methods = sorted({name.split("/")[-1] for name in runs})
        colors = {m: plt.cm.tab10(k % 10) for k, m in enumerate(methods)}
        print(f"best reward within {equal} episodes (equal budget):")
        for name, (xs, ys) in curves.items():
            within = [y for x, y in zip(xs, ys) if x <= equal]
            best = within[-1] if within else float("nan")
            per_eval = runs[name]["records"][0]["n_episodes"]
            status = "" if runs[name]["complete"] else ", in progress"
            label = f"{name} ({per_eval} ep./eval{status}): {best:.3f}"
            style = "--" if "/" in name else "-"
            ax.step(xs, ys, style, where="post", lw=1.6, color=colors[name.split("/")[-1]], label=label)
            print(f"  {name:<20} {best:.3f}   (best overall {ys[-1]:.3f} after {xs[-1]} episodes{status})")
        ax.axvline(equal, color="0.4", ls=":", lw=1)
        ax.set_xlabel("C4 episodes spent")
        ax.set_ylabel("best reward so far (higher is better)")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1), title=f"best within {equal} episodes")
        ax.grid(alpha=0.3)
    else:
        ax.text(0.5, 0.5, "no tuning evaluations could be run or found", ha="center", va="center")
        ax.axis("off")
    ax.set_title("Gain tuning: best-so-far reward per run (dotted: the equal budget)")
    save(fig, "gain_tuning_best_so_far")

# %% [markdown]
# ## Held-out comparison
# ``python -m baselines.rl.evaluate GAINS... --set test --out report.json`` runs gain sets on the
# held-out generated mazes and the six named C4 mazes. Any such report under
# ``baselines/rl/results`` is shown here; without one, a small comparison of the hand gains with
# the best gain set found above is run now (in fast mode: one maze per group, one seed).

# %%
if RunLog is not None:
    from baselines.rl.evaluate import evaluate, groups, load_gains, markdown

    def is_report(path):
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return False
        return isinstance(data, dict) and any("gains_label" in r for r in data.get("rows", []))

    found = [p for p in sorted(RESULTS.glob("**/*.json")) if is_report(p)]
    reports = {p.relative_to(ROOT).as_posix(): json.loads(p.read_text(encoding="utf-8")) for p in found}
    if not reports and runs:
        method, best = max(
            ((m, max(r, key=lambda e: e["reward"])) for m, r in runs.items()), key=lambda mb: mb[1]["reward"]
        )
        gain_sets = [load_gains("hand"), (f"best {method}", best["gains"])]
        mazes = {g: ms[:1] if FAST else ms for g, ms in groups("test").items()}
        print(f"no held-out report found: comparing hand gains with best {method} (evaluation {best['index']})")
        reports = {"(run now)": evaluate(gain_sets, "test", budget(2, 1), 0, budget(2, 1), mazes=mazes)}
    for where, report in reports.items():
        print(f"== {where}: {report['seeds']} seed(s) per maze")
        print(markdown(report))
    if reports:
        report = next(iter(reports.values()))
        labels = list(dict.fromkeys(r["gains_label"] for r in report["rows"]))
        group_names = list(dict.fromkeys(r["group"] for r in report["rows"]))
        rows = {(r["gains_label"], r["group"]): r for r in report["rows"]}
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 0.9 + 0.45 * len(labels)), sharey=True)
        for g, group in enumerate(group_names):
            ys = [k + (g - (len(group_names) - 1) / 2) * 0.25 for k in range(len(labels))]
            for axis, key in ((ax, "cycles_median"), (ax2, "delta_cycles_mean")):
                ci = "cycles_median_ci" if key == "cycles_median" else "delta_cycles_ci"
                values = [rows[(label, group)][key] for label in labels]
                lows = [v - rows[(label, group)][ci][0] for v, label in zip(values, labels)]
                highs = [rows[(label, group)][ci][1] - v for v, label in zip(values, labels)]
                axis.errorbar(values, ys, xerr=[lows, highs], fmt="o", capsize=3, color=f"C{g}",
                              label=f"{group} mazes ({rows[(labels[0], group)]['episodes']} episodes)")  # fmt: skip
        names = []
        for label in labels:
            worst = min(rows[(label, g)]["success"] for g in group_names)
            names.append(label if worst == 1.0 else f"{label} ({100 * worst:.0f} % success)")
        ax.set_yticks(range(len(labels)), names)
        ax.invert_yaxis()
        ax.set_xlabel("cycles to finish, median [95 % CI]")
        ax.set_title("Held-out: cycles (lower is better)")
        ax2.axvline(0, color="0.4", lw=1)
        ax2.set_xlabel(f"cycles − {labels[0]}'s on the same maze and seed, mean [95 % CI]")
        ax2.set_title(f"Paired difference to {labels[0]}")
        for axis in (ax, ax2):
            axis.grid(alpha=0.3, axis="x")
        fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=len(group_names), fontsize=9)
        fig.tight_layout(rect=(0, 0.07, 1, 1))
        save(fig, "gain_tuning_heldout")
