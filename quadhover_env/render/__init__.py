"""Rendering: ``rgb_array`` frames (a 3D view over an altitude and attitude strip, drawn with numpy on a
background matplotlib draws once; see :mod:`.scene`) and the ``human`` window (:mod:`.window`).
"""

from __future__ import annotations

import numpy as np

from ..scenarios import Scenario
from .scene import COLORS, HEIGHT, WIDTH, SceneRenderer
from .window import Window, display_problem

__all__ = ["Renderer", "SceneRenderer", "Window", "display_problem", "COLORS", "WIDTH", "HEIGHT"]


class Renderer:
    """What the env holds: the episode's history, the frame renderer (built at the first frame) and the window."""

    def __init__(self, scenario: Scenario, width: int = WIDTH, height: int = HEIGHT):
        self.scenario = scenario
        self.scene = SceneRenderer(scenario, width, height)
        self.window: Window | None = None

    def clear(self) -> None:
        self.scene.clear()

    def record(self, t: float, state: np.ndarray, wind: np.ndarray) -> None:
        self.scene.record(t, state, wind)

    def frame(self) -> np.ndarray:
        return self.scene.frame()

    def show(self, frame: np.ndarray) -> None:
        if self.window is None:
            self.window = Window()
        self.window.show(frame)

    def close(self) -> None:
        if self.window is not None:
            self.window.close()
            self.window = None
