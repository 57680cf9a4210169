"""``python -m ciberrato_gym.replay TRACE.jsonl``: the trace replay's command line (:mod:`.cli`)."""

from ciberrato_gym.errors import run_cli
from ciberrato_gym.replay.cli import main

run_cli(main)
