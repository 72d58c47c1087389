"""A game episode traced frame by frame, and drawn as a top view over time (a GIF).

The trace is recorded from outside the episode loop, through the objects a
:class:`kicksim.scenarios.game.GameEpisode` is built from, without changing what they compute:
its perception (which is handed the TRUE robot pose and ball every frame, and the true
opponents), and its strategy (which sees the belief - pose estimate with covariance, ball
estimate, remembered opponents - and returns the action, a kick carrying its decision). Both are
wrapped by forwarding proxies that record and pass every call on unchanged. The traced episode's
row is compared with the stored row before anything is drawn, so a trace that disturbed the
episode would be refused, not shown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

CHI2_2DOF_95 = 5.991464547107979


@dataclass
class Frame:
    t: float
    robot: tuple[float, float, float]  # true x, y, theta
    ball: tuple[float, float]  # true
    opponents: list[tuple[float, float]]  # true
    belief: tuple[float, float, float]
    belief_cov_xy: np.ndarray
    ball_estimate: tuple[float, float] | None
    action: str
    kick: dict | None = None  # name, target (believed landing point), decision


@dataclass
class EpisodeTrace:
    frames: list[Frame] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    outcome: str = ""
    duration_s: float = math.nan
    final_ball: tuple[float, float] = (math.nan, math.nan)


class _StrategyRecorder:
    """Forwards everything to the episode's strategy; records each decision cycle."""

    def __init__(self, inner, sink: dict, trace: EpisodeTrace):
        self._inner = inner
        self._sink = sink
        self._trace = trace

    def __getattr__(self, name):
        return getattr(self._inner, name)

    def decide(self, obs):
        from kicksim.strategies.base import Kick

        action = self._inner.decide(obs)
        b = obs.robot
        cov = np.asarray(getattr(b, "cov", np.zeros((3, 3))), float)[:2, :2].copy()
        kick = None
        if isinstance(action, Kick) and obs.ball_xy is not None:
            h = b.theta + action.command.heading_rad
            d = action.command.distance_m
            kick = {
                "name": action.name,
                "reason": action.reason,
                "target": (obs.ball_xy[0] + d * math.cos(h), obs.ball_xy[1] + d * math.sin(h)),
                "decision": action.decision,
            }
        self._trace.frames.append(
            Frame(
                float(obs.t_s),
                self._sink.get("robot", (b.x, b.y, b.theta)),
                self._sink.get("ball", (math.nan, math.nan)),
                list(self._sink.get("opponents", [])),
                (float(b.x), float(b.y), float(b.theta)),
                cov,
                None if obs.ball_xy is None else (float(obs.ball_xy[0]), float(obs.ball_xy[1])),
                type(action).__name__,
                kick,
            )
        )
        return action


def trace_game_trial(params: dict, streams) -> tuple[dict, EpisodeTrace]:
    """Run one game trial with its frames recorded (the truth through ``GameEpisode.on_frame``,
    the decisions through a strategy proxy); returns (its row, the trace)."""
    from kicksim.scenarios.game import GameEpisode, build_kick_model

    ep = GameEpisode(params, streams, kick_model=build_kick_model(params["kick_model"]))
    trace = EpisodeTrace()
    sink: dict[str, Any] = {}

    def on_frame(x, y, theta, ball, opponents):  # the truth of each camera frame
        sink["robot"] = (float(x), float(y), float(theta))
        sink["ball"] = (float(ball[0]), float(ball[1]))
        sink["opponents"] = [(float(a), float(b)) for a, b in opponents]

    ep.on_frame = on_frame
    ep.strategy = _StrategyRecorder(ep.strategy, sink, trace)
    res = ep.run()
    trace.events = list(res.events)
    trace.outcome = res.outcome
    trace.duration_s = float(res.duration_s)
    trace.final_ball = (float(res.final_ball[0]), float(res.final_ball[1]))
    return res.row(), trace


def draw_robot(ax, robot, belief, belief_cov_xy, colour: str = "royalblue") -> None:
    """A robot at its true pose (x, y, theta: a disc and a heading line) and where it believes
    it is (a cyan outline, heading line and the 95% ellipse of ``belief_cov_xy``)."""
    from matplotlib.patches import Circle

    rx, ry, rth = robot
    ax.add_patch(Circle((rx, ry), 0.12, color=colour, zorder=8))
    ax.plot(
        [rx, rx + 0.3 * math.cos(rth)],
        [ry, ry + 0.3 * math.sin(rth)],
        color="navy",
        lw=2,
        zorder=9,
    )
    bx, by, bth = belief
    belief_ellipse(ax, (bx, by), belief_cov_xy, fill=False, color="cyan", lw=1.2, zorder=9)
    ax.add_patch(Circle((bx, by), 0.12, fill=False, color="cyan", lw=1.2, zorder=9))
    ax.plot(
        [bx, bx + 0.3 * math.cos(bth)],
        [by, by + 0.3 * math.sin(bth)],
        color="cyan",
        lw=1,
        zorder=9,
    )


def belief_ellipse(ax, xy, cov, **kw) -> None:
    """Draw the 95% ellipse of a 2-d covariance ``cov`` centred at ``xy`` (matplotlib patch
    keywords in ``kw``)."""
    from matplotlib.patches import Ellipse

    w, v = np.linalg.eigh(np.asarray(cov, float))
    w = np.clip(w, 0.0, None)
    angle = math.degrees(math.atan2(v[1, 1], v[0, 1]))
    r = math.sqrt(CHI2_2DOF_95)
    ax.add_patch(Ellipse(xy, 2 * r * math.sqrt(w[1]), 2 * r * math.sqrt(w[0]), angle=angle, **kw))


def frames_to_show(n: int, max_frames: int, keep=()) -> list[int]:
    """Indices of the frames a GIF shows: every k-th of ``n`` so that about ``max_frames`` remain,
    plus the frames in ``keep`` (kicks) and the last."""
    step = max(1, math.ceil(n / max_frames))
    return sorted(set(range(0, n, step)) | set(keep) | {n - 1})


def canvas_image(canvas) -> np.ndarray:
    """The drawn RGB image of a matplotlib Agg canvas."""
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def write_gif(images: list[np.ndarray], path: str | Path, fps: int) -> Path:
    """Write frames as a looping GIF, atomically (no half-written file on an error)."""
    import imageio.v2 as imageio

    from kicksim.experiment.store import atomic_path

    path = Path(path)
    with atomic_path(path, sync=False) as tmp:
        imageio.mimsave(tmp, images, format="GIF", duration=1.0 / fps, loop=0)  # type: ignore[arg-type]  # imageio's stubs want list[ArrayLike]
    return path


def render_episode(
    trace: EpisodeTrace, path: str | Path, *, title: str = "", max_frames: int = 160, fps: int = 8
) -> Path:
    """Write the episode's top view as a GIF: per shown frame the field, the true ball and robot
    (with its heading), the belief (hollow, with its 95% position ellipse) and ball estimate, the
    true opponents, every kick so far as a line from where it was taken to its believed target
    (x) and where the ball came to rest (dot), and, for the frames after a kick, that kick's
    decision (the candidates' nominal landing points, green valid, red not)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    from kicksim.analysis.decision_plot import draw_field
    from kicksim.core.field import Field

    frames = trace.frames
    if not frames:
        raise ValueError("the episode has no frames to draw")
    kick_idx = [i for i, f in enumerate(frames) if f.kick]
    step = max(1, math.ceil(len(frames) / max_frames))  # as frames_to_show thins them
    shown = frames_to_show(len(frames), max_frames, kick_idx)
    # each kick's rest point: the true ball at the next frame (the episode's end for the last)
    rests = {}
    for i in kick_idx:
        nxt = next((f.ball for f in frames[i + 1 :]), trace.final_ball)
        rests[i] = nxt
    fld = Field()
    fig = Figure(figsize=(7.2, 5.6), dpi=90)
    canvas = FigureCanvasAgg(fig)
    images = []
    for i in shown:
        f = frames[i]
        fig.clear()
        ax = fig.add_axes((0.08, 0.17, 0.9, 0.72))
        draw_field(ax, fld)
        last_kick = max((k for k in kick_idx if k <= i), default=None)
        if last_kick is not None and i - last_kick < 4 * step + 1:
            kick = frames[last_kick].kick
            assert kick is not None  # kick_idx holds the frames with a kick
            dec = kick.get("decision")
            bx, by = frames[last_kick].ball_estimate or frames[last_kick].ball
            for c in getattr(dec, "candidates", ()) or ():
                nx = bx + c.distance_m * math.cos(c.world_heading_rad)
                ny = by + c.distance_m * math.sin(c.world_heading_rad)
                ax.plot(
                    [bx, nx],
                    [by, ny],
                    color="limegreen" if c.valid else "red",
                    lw=0.7,
                    alpha=0.7,
                    zorder=5,
                )
        for k in kick_idx:
            if k > i:
                break
            kf = frames[k]
            x0, y0 = kf.ball
            assert kf.kick is not None
            tx, ty = kf.kick["target"]
            rx, ry = rests[k]
            done = k < i or i == len(frames) - 1
            still = (
                done and math.hypot(rx - x0, ry - y0) < 0.01
            )  # abandoned in Check Ball, or missed
            colour = "0.75" if still else "white"
            ax.plot([x0, tx], [y0, ty], color=colour, lw=1.0, ls="--", zorder=6)
            ax.plot([tx], [ty], marker="x", color=colour, ms=7, mew=2, zorder=7)
            if done and not still:
                ax.plot([x0, rx], [y0, ry], color="darkorange", lw=1.2, zorder=6)
                ax.plot([rx], [ry], marker="o", color="darkorange", ms=4, zorder=7)
        for ox, oy in f.opponents:
            ax.add_patch(Circle((ox, oy), 0.15, color="crimson", zorder=8))
        draw_robot(ax, f.robot, f.belief, f.belief_cov_xy)
        if f.ball_estimate is not None:
            ax.add_patch(
                Circle(f.ball_estimate, 0.05, fill=False, color="orange", lw=1.2, zorder=10)
            )
        ax.add_patch(Circle(f.ball, 0.05, color="darkorange", zorder=10))
        ax.set_xlim(-fld.carpet_half_length, fld.carpet_half_length)
        ax.set_ylim(-fld.carpet_half_width, fld.carpet_half_width)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m), towards the opponent goal")
        ax.set_ylabel("y (m)")
        what = f.action.lower() + (f": {f.kick['name']}" if f.kick else "")
        ax.set_title(
            f"{title}\nt = {f.t:.1f} s: {what}" if title else f"t = {f.t:.1f} s: {what}", fontsize=9
        )
        fig.text(
            0.01,
            0.015,
            "blue: true robot; cyan: its belief, 95% position ellipse; orange: "
            "true ball (hollow: its estimate);\nred: opponents; white x: a kick's believed "
            "target (grey: the ball did not move); orange dot: where it came to rest;\ngreen/red lines after a kick: "
            f"its decision's candidates (valid/invalid). {len(frames)} decision cycles "
            f"({len(shown)} shown), {len(kick_idx)} kicks, outcome {trace.outcome}.",
            fontsize=7.5,
            color="0.15",
        )
        images.append(canvas_image(canvas))
    return write_gif(images, path, fps)
