"""Opponent memory: detected robots stored with the time they were seen, forgotten after 6 s.

The paper (section IV-B): "When an opponent robot is detected in the robot's camera image, its
location and the time it was seen are saved to memory. The location of this opponent is remembered
for 6 seconds". Positions are put in the field frame with the robot's *believed* pose (so
localization error moves remembered opponents too). A new detection within ``merge_radius_m`` of
a remembered opponent (nearest first, each remembered opponent at most once per frame) replaces
it: the memory holds one entry per opponent it has seen, not one per frame.
"""

from __future__ import annotations

import math

from kicksim.core.belief import OpponentEstimate
from kicksim.core.geometry import Pose2D
from kicksim.experiment.schema import Param, Section
from kicksim.scenarios.perception import Detection

OPPONENTS_SECTION = Section(
    {
        "memory_s": Param("float", 6.0, "remember a seen opponent this long (the paper: 6 s)", "s", min=0.0),
        "merge_radius_m": Param("float", 0.4, "a detection this close to a remembered opponent updates it", "m", min=0.0),
    },
    doc="Opponent memory (kicksim.scenarios.opponents.OpponentMemory).",
)


class OpponentMemory:
    """Remembered opponents in the field frame."""

    def __init__(self, memory_s: float = 6.0, merge_radius_m: float = 0.4):
        if memory_s < 0 or merge_radius_m < 0:
            raise ValueError("memory_s and merge_radius_m must be >= 0")
        self.memory_s = float(memory_s)
        self.merge_radius_m = float(merge_radius_m)
        self._items: list[OpponentEstimate] = []

    def clear(self) -> None:
        self._items = []

    def observe(self, robot_belief_pose: Pose2D, detections: list[Detection], t: float) -> None:
        """Store the robot detections of one frame at time ``t`` (other kinds are ignored)."""
        self._forget(t)
        updated: set[int] = set()
        for det in detections:
            if det.kind != "robot":
                continue
            lx, ly = det.local_xy()
            wx, wy = robot_belief_pose.to_world(lx, ly)
            best, best_d = None, self.merge_radius_m
            for i, o in enumerate(self._items):
                if i in updated:
                    continue
                d = math.hypot(o.x - wx, o.y - wy)
                if d <= best_d:
                    best, best_d = i, d
            est = OpponentEstimate(float(wx), float(wy), float(t))
            if best is None:
                self._items.append(est)
                updated.add(len(self._items) - 1)
            else:
                self._items[best] = est
                updated.add(best)

    def _forget(self, t: float) -> None:
        self._items = [o for o in self._items if t - o.seen_at_s <= self.memory_s]

    def remembered(self, t: float) -> list[OpponentEstimate]:
        """Opponents seen within the last ``memory_s`` seconds before ``t``."""
        self._forget(t)
        return list(self._items)
