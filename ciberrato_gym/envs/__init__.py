"""Gymnasium environments over the CiberRato core."""

from .ciberrato_env import CiberRatoEnv

__all__ = ["CiberRatoEnv"]
