"""``wear-reducer estimate-wear``: the wear observer offline (sim_core.monitoring.observer, issue #15 item 3).

Reads a CSV of the signals a car has (``time_s, motor_angle_rad, motor_speed_rad_s,
wheel_angle_rad, wheel_speed_rad_s, motor_torque_nm``; ``wear-reducer replay RUN --export-sensors
FILE.csv`` writes one from a recording) and prints the equivalent clearance with its interval.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from sim_core.commands.common import emit_json
from sim_core.monitoring.observer import ObserverSettings, estimate_wear, samples_from_csv
from sim_core.validate import ParameterError

if TYPE_CHECKING:
    import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "estimate-wear",
        help="backlash and mean flank wear from motor/wheel angle, speed and torque signals (a CSV)",
        description="The wear observer (docs/observer.md): the lost motion at torque reversals at standstill, "
        "separated from the drive line's elastic wind-up by the sign of the torque, as the equivalent clearance "
        "along the lines of action with a 90 %% interval (a cluster-robust t interval over the half-cycles), the "
        "reversals used and the implied mean flank wear, and a load-sharing check (a knee in the wind-up: a planet "
        "taking load inside the fitted torque range, so that the estimate is not the mean over the planets); or why "
        "it is not observable.",
    )
    p.add_argument("--signals", required=True, metavar="FILE.csv", help="the sensor signals (columns: docs/observer.md)")
    p.add_argument("--ratio", type=float, default=3.0, help="motor speed / wheel speed (default 3)")
    p.add_argument("--healthy-backlash-sum", type=float, default=1e-5, metavar="M",
                   help="b_sp + b_rp of the healthy reducer [m] (default 1e-5), for the implied wear")
    p.add_argument("--level", type=float, default=0.9, help="level of the interval (default 0.9)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    try:
        cfg = ObserverSettings(ratio=a.ratio, healthy_backlash_sum_m=a.healthy_backlash_sum, level=a.level)
        est = estimate_wear(samples_from_csv(a.signals), cfg)
    except (ParameterError, OSError) as exc:
        print(f"wear-reducer estimate-wear: {exc}", file=sys.stderr)
        return 2
    if a.json:
        emit_json(est.as_dict())
    elif not est.observable:
        print(f"not observable: {est.reason}")
    else:
        lo, hi = est.interval_m
        print(f"equivalent clearance b_sp + b_rp = {est.backlash_sum_m * 1e6:.3f} um "
              f"({est.level:.0%} interval {lo * 1e6:.3f}-{hi * 1e6:.3f} um), {est.reversals} reversals; "
              f"lost motion {est.lost_motion_rad:.4g} rad at the motor; implied mean flank wear "
              f"{est.mean_flank_wear_m * 1e6:.3f} um")
        print(f"load sharing: {est.load_sharing} (stiffening {100 * est.stiffening:+.1f} %, t {est.stiffening_t:+.2f}, "
              f"one-sided p {est.stiffening_p:.3g}): {est.advice}")
    return 0
