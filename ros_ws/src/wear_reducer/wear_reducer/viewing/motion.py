"""What the Rerun sink logs of the live motion classes (issue #14, item 5), kept apart from
:mod:`wear_reducer.rerun_sink`, which calls it:

* ``twin/motion_share``: after each live window (``/reducer/lyapunov``), the share [%] of the
  analysed time so far in each class of :data:`wear_reducer.recording.motion_map.CATEGORIES`
  (the window's own verdict, weighted by its span);
* ``twin/motion_map/windows``: every live window so far at its mean (motor speed [rad/s],
  -motor torque [N m]; minus so that drive is up in Rerun's 2D view, whose y points down)
  over its span, coloured by class (:func:`sim_core.analysis.steady.operating_window` on the
  operating-point samples received); ``twin/motion_map/path``: the cycle's (speed, -torque)
  path up to the window's end.  Both logged whole at each window (latest-at: the map so far).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from sim_core.analysis.steady import operating_window
from wear_reducer.recording.motion_map import CATEGORIES, window_category
from wear_reducer.viewing.timeline import TIMELINE, ns

__all__ = ["MotionLog", "CLASS_RGB"]

#: colours of the classes, in the order of recording.motion_map.CATEGORIES
CLASS_RGB = ((31, 119, 180), (23, 190, 207), (44, 160, 44), (214, 39, 40), (255, 127, 14), (127, 127, 127),
             (200, 200, 200), (0, 0, 0))


class MotionLog:
    """The live class shares and map of one :class:`wear_reducer.viewing.logger.TwinRerunLogger`."""

    def __init__(self, logger: Any) -> None:
        self.log = logger
        self.seconds: dict[str, float] = {}  # analysed seconds per class
        self._op: tuple[list, list, list] = ([], [], [])  # operating-point samples: stamp, speed, torque
        self.points: list[tuple[float, float, str]] = []  # each window's mean (speed, torque) and class

    def operating_point(self, op: dict) -> None:
        if not self._op[0] or op["stamp"] > self._op[0][-1]:
            for col, k in zip(self._op, ("stamp", "motor_speed", "motor_torque")):
                col.append(float(op[k]))

    def window(self, ly: Mapping[str, Any]) -> None:
        """A live LyapunovEstimate (decoded fields)."""
        cat = window_category(ly)
        t, dur = float(ly["stamp"]), max(float(ly["window_duration"]), 0.0)
        self.seconds[cat] = self.seconds.get(cat, 0.0) + dur
        total = sum(self.seconds.values())
        if total > 0:
            self.log._scalar("twin/motion_share", [t], [[100.0 * self.seconds.get(c, 0.0) / total for c in CATEGORIES]],
                             [f"{c} [% of analysed time]" for c in CATEGORIES])
        if not self._op[0]:
            return
        o = operating_window(*self._op, t - dur, t)
        self.points.append((o.motor_speed_mean, o.motor_torque_mean, cat))
        rgb = dict(zip(CATEGORIES, CLASS_RGB))
        rr, rec = self.log.rr, self.log.rec
        rec.set_time(TIMELINE, duration=ns(t))
        rec.log("twin/motion_map/windows", rr.Points2D([[w, -q] for w, q, _ in self.points], radii=1.5,
                                                       colors=[rgb[c] for _, _, c in self.points],
                                                       labels=[c for _, _, c in self.points]))
        ts, ws, qs = (np.asarray(c, dtype=float) for c in self._op)
        k = ts <= t
        if int(k.sum()) >= 2:
            rec.log("twin/motion_map/path", rr.LineStrips2D([np.column_stack([ws[k], -qs[k]])], colors=[(150, 150, 150)]))
        for ent in ("twin/motion_map/windows", "twin/motion_map/path"):
            self.log.rows[ent] = self.log.rows.get(ent, 0) + 1
