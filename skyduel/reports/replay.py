"""Engagement replays: an animation of one pursuit-evasion engagement, top (x, y) and side (x, z) views.

Each frame shows the arena box, both drones with a fading trail, the pursuer's capture sphere (a circle of
the capture radius in both views), and a label with the time and, on the last frames, the outcome. GIFs
are written with matplotlib's ``PillowWriter``, MP4 with ``FFMpegWriter`` (needs ``ffmpeg`` on PATH).
The module needs only numpy and matplotlib: ``skyduel.replay`` builds ``Engagement`` objects from a
simulated game or a hardware trial log.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from skyduel.errors import ConfigError

__all__ = ["OUTCOME_LABELS", "Arena", "Engagement", "ReplayScene", "draw_arena", "engagements_from_rollouts",
           "render_replay", "replay_animation"]

OUTCOME_LABELS = {0: "running", 1: "capture", 2: "escape", 3: "pursuer out of bounds",
                  4: "evader out of bounds"}
_COLORS = {"pursuer": "tab:blue", "evader": "tab:red"}
_OUTCOME_COLORS = {1: "tab:green", 2: "tab:gray", 3: "tab:orange", 4: "tab:purple"}


@dataclasses.dataclass(frozen=True)
class Arena:
    """The arena box [m] and the capture radius [m] (``GameConfig``'s arena_low/arena_high)."""

    low: tuple[float, float, float] = (-2.0, -2.5, 0.0)
    high: tuple[float, float, float] = (2.0, 2.5, 2.0)
    capture_radius: float = 0.1

    @classmethod
    def of(cls, config: Any) -> Arena:
        """The arena of a ``GameConfig`` (or anything with arena_low, arena_high, capture_radius)."""
        return cls(tuple(config.arena_low), tuple(config.arena_high), float(config.capture_radius))


@dataclasses.dataclass(frozen=True)
class Engagement:
    """One engagement: times (T,) [s], positions (T, 3) [m] per role, the outcome code and a title."""

    time: np.ndarray  # (T,) s from the engagement start
    pursuer: np.ndarray  # (T, 3) world position [m]
    evader: np.ndarray  # (T, 3) world position [m]
    outcome: int
    title: str = ""

    def __post_init__(self) -> None:
        """Check shapes."""
        count = len(self.time)
        if count < 1:
            raise ConfigError("an engagement needs at least one sample")
        for role in ("pursuer", "evader"):
            if np.shape(getattr(self, role)) != (count, 3):
                raise ConfigError(f"{role} positions have shape {np.shape(getattr(self, role))}, "
                                  f"expected ({count}, 3)")

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample."""
        return float(self.time[-1] - self.time[0])

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions of both drones linearly interpolated at ``times``: two (F, 3) arrays."""
        def interpolate(path: np.ndarray) -> np.ndarray:
            return np.stack([np.interp(times, self.time, path[:, axis]) for axis in range(3)], axis=1)

        return interpolate(np.asarray(self.pursuer, dtype=np.float64)), interpolate(
            np.asarray(self.evader, dtype=np.float64))


def engagements_from_rollouts(rollouts: pd.DataFrame, dt: float) -> list[Engagement]:
    """The engagements of a recorded-rollouts frame (``skyduel.runner.rollouts``), sampled every ``dt``."""
    result = []
    for _, frame in rollouts.groupby("engagement", sort=True):
        paths = {role: frame[frame["role"] == role].sort_values("step") for role in ("pursuer", "evader")}
        count = min(len(paths["pursuer"]), len(paths["evader"]))
        if count == 0:
            continue
        xyz = {role: paths[role][["x", "y", "z"]].to_numpy(dtype=np.float64)[:count] for role in paths}
        result.append(Engagement(np.arange(count) * dt, xyz["pursuer"], xyz["evader"],
                                 int(frame["outcome"].iloc[0]), str(frame["title"].iloc[0])))
    return result


def draw_arena(ax: Any, arena: Arena, axes: tuple[int, int] = (0, 1), margin: float = 0.15) -> None:
    """Draw the arena box's projection on ``axes`` (0 x, 1 y, 2 z) and fit the limits to it."""
    from matplotlib.patches import Rectangle

    first, second = axes
    low, high = np.asarray(arena.low), np.asarray(arena.high)
    ax.add_patch(Rectangle((low[first], low[second]), high[first] - low[first], high[second] - low[second],
                           fill=False, edgecolor="black", linewidth=1.2, linestyle="--"))
    ax.set_xlim(low[first] - margin, high[first] + margin)
    ax.set_ylim(low[second] - margin, high[second] + margin)
    ax.set_aspect("equal")
    names = "xyz"
    ax.set_xlabel(f"{names[first]} [m]")
    ax.set_ylabel(f"{names[second]} [m]")


class ReplayScene:
    """The figure of a replay and its per-frame ``update``; frames are real time at ``fps``."""

    def __init__(self, engagement: Engagement, arena: Arena | None = None, *, fps: float = 25.0,
                 trail_s: float = 1.5, size: tuple[float, float] = (8.0, 4.0)) -> None:
        """Lay out the arena views once; ``update(frame)`` moves the drones, trails and label."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.patches import Circle

        if fps <= 0:
            raise ConfigError(f"fps must be positive, got {fps}")
        arena = arena or Arena()
        self.engagement = engagement
        self.fps = float(fps)
        self.times = engagement.time[0] + np.arange(int(np.floor(engagement.duration * fps)) + 1) / fps
        pursuer, evader = engagement.at(self.times)
        self.positions = {"pursuer": pursuer, "evader": evader}
        self.trail = max(round(trail_s * fps), 1)
        self.figure = Figure(figsize=size, layout="constrained")
        FigureCanvasAgg(self.figure)
        top, side = self.figure.subplots(1, 2)
        self.artists: list[tuple[str, tuple[int, int], Any, Any, Any]] = []
        for ax, axes, title in ((top, (0, 1), "top view (x, y)"), (side, (0, 2), "side view (x, z)")):
            draw_arena(ax, arena, axes)
            ax.set_title(title, fontsize=9)
            for role, color in _COLORS.items():
                (line,) = ax.plot([], [], "-", color=color, alpha=0.5, linewidth=1.5)
                (dot,) = ax.plot([], [], "o", color=color, markersize=6, label=role)
                sphere = None
                if role == "pursuer":
                    sphere = Circle((0.0, 0.0), arena.capture_radius, fill=False, edgecolor=color,
                                    linewidth=1.0)
                    ax.add_patch(sphere)
                self.artists.append((role, axes, line, dot, sphere))
        top.legend(loc="upper right", fontsize=7)
        self.label = self.figure.suptitle("", fontsize=10)
        self.final = OUTCOME_LABELS.get(int(engagement.outcome), str(engagement.outcome))
        self.update(0)
        self.figure.canvas.draw()
        self.figure.set_layout_engine("none")  # the layout is fixed now: no re-solve on every frame
        self._animated = [self.label, *(a for _, _, *items in self.artists for a in items if a is not None)]
        self._background: Any = None

    def render(self, frame: int, dpi: float) -> np.ndarray:
        """Frame ``frame`` as an RGBA array (H, W, 4) at ``dpi``: the static axes are drawn once and the
        moving artists blitted over them (text layout of ticks is most of a full draw's cost)."""
        canvas = self.figure.canvas
        if self._background is None or self.figure.dpi != dpi:
            self.figure.set_dpi(dpi)
            for artist in self._animated:
                artist.set_animated(True)
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.figure.bbox)
        self.update(frame)
        canvas.restore_region(self._background)
        for artist in self._animated:
            self.figure.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba()).copy()

    @property
    def frames(self) -> int:
        """Number of frames."""
        return len(self.times)

    def update(self, frame: int) -> list[Any]:
        """Show frame ``frame``; returns the changed artists."""
        changed: list[Any] = []
        for role, (first, second), line, dot, sphere in self.artists:
            path = self.positions[role][max(0, frame - self.trail):frame + 1]
            line.set_data(path[:, first], path[:, second])
            dot.set_data([path[-1, first]], [path[-1, second]])
            changed += [line, dot]
            if sphere is not None:
                sphere.center = (path[-1, first], path[-1, second])
                changed.append(sphere)
        last = frame == self.frames - 1
        self.label.set_text(f"{self.engagement.title}   t = {self.times[frame] - self.times[0]:5.2f} s   "
                            f"{self.final if last else 'running'}")
        self.label.set_color(_OUTCOME_COLORS.get(int(self.engagement.outcome), "black") if last else "black")
        return [*changed, self.label]


def replay_animation(engagement: Engagement, arena: Arena | None = None, *, fps: float = 25.0,
                     trail_s: float = 1.5, size: tuple[float, float] = (8.0, 4.0)) -> Any:
    """A ``FuncAnimation`` of the engagement in real time at ``fps`` (for notebooks and windows)."""
    from matplotlib.animation import FuncAnimation

    scene = ReplayScene(engagement, arena, fps=fps, trail_s=trail_s, size=size)
    return FuncAnimation(scene.figure, scene.update, frames=scene.frames, interval=1000.0 / fps)


def _blit_pillow_writer() -> type:
    """``PillowWriter`` that takes ready RGBA frames (``grab_rgba``) instead of redrawing the figure."""
    from matplotlib import animation
    from PIL import Image

    class BlitPillowWriter(animation.PillowWriter):
        def grab_rgba(self, rgba: np.ndarray) -> None:
            """Append one frame; quantized once here to a 64-colour adaptive palette."""
            image = Image.fromarray(rgba[..., :3])
            self._frames.append(image.quantize(colors=64, method=Image.Quantize.MEDIANCUT))

    return BlitPillowWriter


def _blit_ffmpeg_writer() -> type:
    """``FFMpegWriter`` that pipes ready RGBA frames (``grab_rgba``) to ffmpeg."""
    from matplotlib import animation

    class BlitFFMpegWriter(animation.FFMpegWriter):
        def grab_rgba(self, rgba: np.ndarray) -> None:
            """Write one raw RGBA frame to ffmpeg's stdin."""
            self._proc.stdin.write(np.ascontiguousarray(rgba).tobytes())

    return BlitFFMpegWriter


def render_replay(engagement: Engagement, path: str | Path, arena: Arena | None = None, *,
                  fps: float = 25.0, dpi: int = 72, trail_s: float = 1.5,
                  size: tuple[float, float] = (8.0, 4.0)) -> Path:
    """Write the replay to ``path``: ``.gif`` (Pillow) or ``.mp4`` (ffmpeg); returns the path."""
    from matplotlib import animation

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        writer: Any = _blit_pillow_writer()(fps=fps)
    elif suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise ConfigError(f"{path}: writing MP4 needs ffmpeg on PATH (e.g. `apt-get install ffmpeg`); "
                              "write a .gif instead")
        writer = _blit_ffmpeg_writer()(fps=fps)
    else:
        raise ConfigError(f"{path}: a replay is written as .gif or .mp4, not {suffix or 'no suffix'!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.stem}.partial{suffix}")
    scene = ReplayScene(engagement, arena, fps=fps, trail_s=trail_s, size=size)
    # The writer's own frame loop: one draw per frame (FuncAnimation.save draws each frame twice).
    scene.figure.set_dpi(dpi)
    with writer.saving(scene.figure, str(temporary), dpi):
        for frame in range(scene.frames):
            writer.grab_rgba(scene.render(frame, dpi))
    temporary.replace(path)  # a half-written replay never takes the place of a good one
    return path

