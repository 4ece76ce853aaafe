"""What the Rerun sink logs of the sensors' readers (issue #15), kept apart from
:mod:`wear_reducer.rerun_sink`, which calls it:

* ``twin/observer/backlash_sum``: the wear observer's estimate of b_sp + b_rp and its interval
  [um] at each estimate's stamp (``/reducer/wear_estimate``, observable ones), and
  ``twin/observer/truth``: b_sp + b_rp of the newest wear state the sink has seen at that
  stamp (``/reducer/wear_state``; the replay report's truth, recording/observer.py);
* ``twin/condition/<signal>/<indicator>``: each window's condition indicators at its end
  (``/reducer/condition``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from wear_reducer.messages.fields import CONDITION_INDICATORS, condition_fields, wear_estimate_fields
from wear_reducer.messages.topics import TYPE_COND, TYPE_EST
from wear_reducer.recording.observer import clearance, held_at

__all__ = ["ReaderLog"]


class ReaderLog:
    """The observer's and the condition node's entities of one TwinRerunLogger."""

    def __init__(self, logger: Any) -> None:
        self.log = logger
        self._truth: list[tuple[float, float]] = []  # (stamp, b_sp + b_rp [m]) of the wear states seen

    def wear_state(self, w: Mapping[str, Any]) -> None:
        b = clearance(w["meshes"])
        if math.isfinite(b):  # both meshes present
            self._truth.append((w["stamp"], b))
            self._truth.sort()

    def add(self, type_name: str, msg: Any) -> None:
        if type_name == TYPE_EST:
            e = wear_estimate_fields(msg)
            if not e["observable"]:
                return
            t = e["stamp"]
            self.log._scalar("twin/observer/backlash_sum", [t], [[1e6 * e["backlash_sum"], 1e6 * e["low"],
                                                                   1e6 * e["high"]]],
                             ["estimate [um]", "interval low [um]", "interval high [um]"])
            truth = float(held_at([s for s, _ in self._truth], [b for _, b in self._truth], t))
            if math.isfinite(truth):
                self.log._scalar("twin/observer/truth", [t], [1e6 * truth], ["truth b_sp + b_rp [um]"])
        elif type_name == TYPE_COND:
            c = condition_fields(msg)
            for k in CONDITION_INDICATORS:
                unit = f" [{c['units']}]" if k == "rms" else ""
                self.log._scalar(f"twin/condition/{c['signal']}/{k}", [c["stamp"]], [c[k]], [f"{k}{unit}"])
