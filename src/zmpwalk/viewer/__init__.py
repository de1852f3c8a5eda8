"""Replay of recorded runs: the scene of an instant, its robot geometry, a viser viewer."""
