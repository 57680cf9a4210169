"""Baseline agents for the CiberRato Gymnasium envs (classical control, later learned ones)."""
