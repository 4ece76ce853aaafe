"""The streaming chunk: what a digital twin publishes for each stretch of simulated time.

:meth:`sim_core.dynamics.stepper.Stepper.advance_periods` integrates whole excitation periods and
returns a :class:`Chunk`: decimated samples of every mesh and shaft in SI units, the mesh
forces and stiffnesses at those samples, the Poincare points (phase 0 of every period) and
the mean mesh loads over *every* RK4 step of the chunk (the load a wear model needs).

Time is counted in integer RK4 steps: within one operating-point segment the time of step
``j`` is ``(tau_0 + j h) / w_d``, never an accumulated ``tau += h``; so a chunk's samples do
not depend on how the run was cut into chunks, and a twin that integrates the same
periods in chunks of another size publishes bit-equal arrays.  Decimation is counted from
the start of the run (sample when the global step index is a multiple of ``decimation``).

Units (REP 103): displacements along the lines of action [m], their rates [m/s], shaft
twists [rad] (motor-sun: X_ms / R_s, carrier-wheel: X_cw / R_c, the dimensionless shaft
coordinates being displacements at those radii), twist rates [rad/s], forces [N] (elastic
plus damping, sim_core.dynamics.equations), stiffness [N/m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sim_core.dynamics.scaling import Scales

__all__ = ["StateSamples", "Chunk", "SHAFT_NAMES", "state_samples_si", "publish_decimation"]

SHAFT_NAMES = ("input", "output")  # motor-to-sun shaft, carrier-to-wheel shaft


@dataclass(frozen=True)
class StateSamples:
    """Samples of the reducer state in SI units; per-mesh arrays are (samples, planets),
    per-shaft arrays (samples, 2) in the order of :data:`SHAFT_NAMES`."""

    t_s: np.ndarray
    sun_planet_m: np.ndarray
    sun_planet_m_s: np.ndarray
    planet_ring_m: np.ndarray
    planet_ring_m_s: np.ndarray
    shaft_rad: np.ndarray
    shaft_rad_s: np.ndarray

    def __len__(self) -> int:
        return int(self.t_s.size)


@dataclass(frozen=True)
class DriveSignals:
    """What a car's sensors would see of the reducer, the true values at the chunk's samples
    (sim_core.monitoring.sensors adds the sensors' resolution, noise and latency; issue #15): time [s],
    motor (sun) angle [rad] and speed [rad/s], wheel (carrier, hub) angle [rad] and speed
    [rad/s], motor torque [N m].  Angles from the start of the run: the wheel's is the mesh
    phase's rotation (mesh cycles / Z_r, the no-slip rotation the excitation follows) plus, with
    a drive line, the hub's deviation (the belt's slip and the sidewall's twist); the motor's
    is i times the wheel's plus the drive line's wind-up and lost motion referred to the motor,
    (X_ms + X_sp + X_rp + e_sp + e_rp + 2 X_cw) / R_s (docs/model.md, "Bodies, coordinates").
    The motor torque is the drive line's (its loop's state) or the reference."""

    t_s: np.ndarray
    motor_angle_rad: np.ndarray
    motor_speed_rad_s: np.ndarray
    wheel_angle_rad: np.ndarray
    wheel_speed_rad_s: np.ndarray
    motor_torque_nm: np.ndarray


@dataclass(frozen=True)
class Chunk:
    """Output of one :meth:`Stepper.advance_periods` call.

    samples: decimated states; step_index (n,): global RK4 step index of each sample
    (steps since the start of the run); sun_planet_force_n / planet_ring_force_n and
    sun_planet_stiffness_n_per_m / planet_ring_stiffness_n_per_m: (n, planets) at the
    samples; poincare: the states at phase 0 of each period that ended in the chunk;
    poincare_period_index: the index of each (periods since the start, 1-based: the
    point that closes period p has index p); mean_*_force_n: mean over every RK4 step of
    the chunk and every planet; start_s / end_s: chunk span; periods: its length;
    sun_planet_flank_load_sum_n / planet_ring_flank_load_sum_n (2, steps_per_period): sums
    of max(F, 0) (row 0, drive flank) and max(-F, 0) (row 1, coast flank) per mesh-phase
    bin over every step and planet, each step weighted per mesh cycle (1 / the steps of its
    period in its bin), flank_load_count (steps_per_period,) the mesh cycles per bin (the
    weights' sum: sums / count is the mean over mesh cycles, sim_core.mesh.phase_load: the dynamic
    load where on the profile it acts; zeros at standstill, where no mesh cycle passes);
    peak_mesh_deflection_m: the largest |X_sp| or |X_rp| [m] over every step of the chunk
    (the deflection bound of a drive line, sim_node ``deflection_limit``); tyre_work_j and
    mean_tyre_force_n: with a drive line (sim_core.dynamics.models.DriveLineModel) the tyre's work on
    the road over the chunk and its mean longitudinal force, None with the paper's torques;
    signals: the :class:`DriveSignals` at the samples.
    """

    samples: StateSamples
    step_index: np.ndarray
    sun_planet_force_n: np.ndarray
    planet_ring_force_n: np.ndarray
    sun_planet_stiffness_n_per_m: np.ndarray
    planet_ring_stiffness_n_per_m: np.ndarray
    poincare: StateSamples
    poincare_period_index: np.ndarray
    mean_sun_planet_force_n: float
    mean_planet_ring_force_n: float
    start_s: float
    end_s: float
    periods: int
    mesh_frequency_hz: float
    motor_speed_rad_s: float
    sun_planet_flank_load_sum_n: np.ndarray | None = None
    planet_ring_flank_load_sum_n: np.ndarray | None = None
    flank_load_count: np.ndarray | None = None
    peak_mesh_deflection_m: float = 0.0
    tyre_work_j: float | None = None
    mean_tyre_force_n: float | None = None
    signals: DriveSignals | None = None


def state_samples_si(t_s: np.ndarray, x_sp: np.ndarray, v_sp: np.ndarray, x_rp: np.ndarray, v_rp: np.ndarray,
                     x_ms: np.ndarray, v_ms: np.ndarray, x_cw: np.ndarray, v_cw: np.ndarray, sc: Scales) -> StateSamples:
    """Dimensionless model coordinates -> :class:`StateSamples` on the run's ``Scales``.

    x_sp ... v_rp (n, planets) mesh coordinates; x_ms, v_ms, x_cw, v_cw (n,) shaft
    coordinates (displacements at R_s and R_c).  Displacements scale by b_d, velocities
    by b_d w_d; a shaft's twist is its displacement over its radius."""
    xd, vd = sc.b_d, sc.b_d * sc.omega_d
    return StateSamples(
        t_s=np.ascontiguousarray(t_s, dtype=float),
        sun_planet_m=np.ascontiguousarray(x_sp * xd), sun_planet_m_s=np.ascontiguousarray(v_sp * vd),
        planet_ring_m=np.ascontiguousarray(x_rp * xd), planet_ring_m_s=np.ascontiguousarray(v_rp * vd),
        shaft_rad=np.column_stack([x_ms * (xd / sc.R_s), x_cw * (xd / sc.R_c)]),
        shaft_rad_s=np.column_stack([v_ms * (vd / sc.R_s), v_cw * (vd / sc.R_c)]),
    )


def publish_decimation(steps_per_period: int, step_rate_hz: float, publish_rate_hz: float,
                       min_samples_per_period: float) -> int:
    """The RK4 steps per published sample: the nearest to ``publish_rate_hz``, but never so
    many that an excitation period gets fewer than ``min_samples_per_period`` samples.

    d = max(1, min(round(f_step / f_pub), floor(n / s_min))), n the steps per period: at
    high speed the publish rate rises with the mesh frequency (Omega_m 0.83, 5375 Hz, at a
    25 kHz rate would give 4.65 samples per period, too few for the live analysis; issue
    #20, item 2), so the published series serves the analysis at every speed."""
    if not (min_samples_per_period >= 1 and min_samples_per_period <= steps_per_period):
        raise ValueError(f"min_samples_per_period = {min_samples_per_period!r} is invalid: allowed "
                         f"[1, {steps_per_period}] (the steps per period)")
    if not (publish_rate_hz > 0 and math.isfinite(publish_rate_hz)):
        raise ValueError(f"publish_rate_hz = {publish_rate_hz!r} is invalid: allowed (0, inf) Hz")
    if not (step_rate_hz > 0 and math.isfinite(step_rate_hz)):
        raise ValueError(f"step_rate_hz = {step_rate_hz!r} is invalid: allowed (0, inf) Hz")
    by_rate = max(1, int(round(step_rate_hz / publish_rate_hz)))
    return max(1, min(by_rate, int(math.floor(steps_per_period / min_samples_per_period + 1e-9))))
