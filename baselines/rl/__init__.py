"""Automatic tuning of the classical agent's eight controller gains (issue 6).

``gains`` maps actions in [-1, 1]⁸ to ``Gains``; ``episodes`` runs and scores C4 episodes;
``env`` wraps one tuning evaluation as a Gymnasium bandit env; ``tune`` and ``evaluate`` are the
command lines (``python -m baselines.rl.tune`` / ``python -m baselines.rl.evaluate``).
"""
