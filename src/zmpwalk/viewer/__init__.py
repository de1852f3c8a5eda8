"""Replay of runs: the scene of an instant, its robot geometry, a viser viewer.

- :class:`RecordedRun` reads a run directory and gives a :class:`SceneFrame` at any time;
- :class:`Scene` draws frames in a viser server (from a recording or a live loop);
- :func:`serve_replay` serves a run with a timeline (:class:`ReplayViewer`).

viser is imported only when a scene or viewer is made.
"""

from zmpwalk.viewer.recording import RecordedRun, SceneFrame, load_run

__all__ = ["RecordedRun", "ReplayViewer", "Scene", "SceneFrame", "load_run", "serve_replay"]


def __getattr__(name: str) -> object:
    if name in ("ReplayViewer", "serve_replay"):
        from zmpwalk.viewer import replay

        return getattr(replay, name)
    if name == "Scene":
        from zmpwalk.viewer.scene import Scene

        return Scene
    raise AttributeError(name)
