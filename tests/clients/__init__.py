"""Test-only clients of the UDP server, written from the protocol description (spec §9)."""
