"""The classical agent behind the official UDP contract: ``run.sh`` starts ``client.py`` (spec §9)."""
