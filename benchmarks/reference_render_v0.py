"""REFERENCE ONLY: the renderer as it was at commit 7027ec9 (quadhover_env/render.py), before the 3D view.

benchmarks/bench_render.py times it in the same process as today's renderer, so the speed-up is a
measured ratio. Not used by the package. It rebuilds a matplotlib figure every frame (clf, subplots,
tight_layout, draw). Only the imports differ from the original.

Original docstring:

Frames for ``render_mode="rgb_array"`` / ``"human"``: a side view (x vs altitude) and the altitude trace.

Drawn with matplotlib's Agg canvas, imported only when a frame is first needed.
"""

from __future__ import annotations

import numpy as np

from quadhover_env.scenarios import Scenario
from quadhover_env.state import S


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise ImportError("rendering needs matplotlib: pip install matplotlib") from exc
    return plt


class Renderer:
    """Keeps the episode's history and draws H x W x 3 uint8 frames."""

    def __init__(self, scenario: Scenario, width: int = 640, height: int = 320):
        self.scenario = scenario
        self.size = (width, height)
        self.clear()
        self._fig = None
        self._window = None

    def clear(self) -> None:
        self.t: list[float] = []
        self.states: list[np.ndarray] = []
        self.winds: list[np.ndarray] = []

    def record(self, t: float, state: np.ndarray, wind: np.ndarray) -> None:
        self.t.append(t)
        self.states.append(state.copy())
        self.winds.append(wind.copy())

    def frame(self) -> np.ndarray:
        plt = _pyplot()
        if self._fig is None:
            w, h = self.size
            self._fig = plt.figure(figsize=(w / 80, h / 80), dpi=80)
        fig = self._fig
        fig.clf()
        side, trace = fig.subplots(1, 2)
        x = self.states[-1]
        target = self.scenario.target
        arm = 0.3
        c, s = np.cos(x[S.THETA]), np.sin(x[S.THETA])
        # side view seen from the east: x north to the right, altitude up; pitch tilts the arm
        side.plot([x[S.X] - arm * c, x[S.X] + arm * c], [-x[S.Z] + arm * s, -x[S.Z] - arm * s], "k-", lw=3)
        side.plot(target[0], -target[2], "r+", ms=12)
        side.axhline(0.0, color="saddlebrown")
        side.set_xlim(target[0] - 2, target[0] + 2)
        side.set_ylim(-0.2, 3.0)
        side.set_xlabel("x (north), m")
        side.set_ylabel("altitude, m")
        side.set_title(f"t = {self.t[-1]:.2f} s")
        hist = np.asarray(self.states)
        trace.plot(self.t, -hist[:, S.Z], label="altitude")
        trace.axhline(-target[2], color="r", ls="--", label="set point")
        wind = np.asarray(self.winds)
        trace.plot(self.t, -wind[:, 2], color="g", lw=0.8, label="updraft, m/s")
        trace.set_xlim(0, self.scenario.duration)
        trace.set_xlabel("time, s")
        trace.legend(loc="lower right", fontsize=7)
        fig.tight_layout()
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    def show(self, frame: np.ndarray) -> None:
        plt = _pyplot()
        if self._window is None:
            plt.ion()
            self._window = plt.figure("QuadHover")
            self._image = self._window.gca().imshow(frame)
            self._window.gca().axis("off")
        else:
            self._image.set_data(frame)
        self._window.canvas.draw_idle()
        plt.pause(0.001)

    def close(self) -> None:
        if self._fig is not None or self._window is not None:
            plt = _pyplot()
            for fig in (self._fig, self._window):
                if fig is not None:
                    plt.close(fig)
        self._fig = self._window = None
