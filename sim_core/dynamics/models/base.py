"""What a reducer model is to the integrator: the interface the symmetric and the general
model implement (:mod:`sim_core.dynamics.models.symmetric`, :mod:`sim_core.dynamics.models.general`).

The integrator (:mod:`sim_core.dynamics.simulate`, :mod:`sim_core.dynamics.stepper`,
:mod:`sim_core.dynamics.models.equilibrium`) knows no model by name; everything that differs between
the models comes from a :class:`ReducerModel`:

* :meth:`~ReducerModel.parameters`: the parameter arrays its kernels take (the model's
  own layout: ``(p,)`` for the symmetric model, ``(p, q)`` for the general one, p in the
  layout of :data:`sim_core.dynamics.scaling.PARAM_NAMES`);
* :meth:`~ReducerModel.tables` / :meth:`~ReducerModel.excitation_at`: the per-period
  excitation table (:mod:`sim_core.dynamics.tables`);
* :meth:`~ReducerModel.state_size` / :meth:`~ReducerModel.state_names`;
* :meth:`~ReducerModel.run`: the numba RK4 run kernel (:mod:`sim_core.dynamics.kernels`);
* :meth:`~ReducerModel.series` / :meth:`~ReducerModel.stiffness`: mesh and shaft
  coordinates and forces at a series of states (its forces-series kernel), the mesh
  stiffness at their phases, from which the SI samples of a
  :class:`sim_core.dynamics.stream.Chunk` and the fields of a
  :class:`sim_core.dynamics.simulate.SimulationResult` are assembled without knowing the layout;
* :meth:`~ReducerModel.equilibrium_problem`: the static-equilibrium residual and its
  Jacobian, solved by :func:`sim_core.dynamics.models.equilibrium.static_equilibrium`;
* :meth:`~ReducerModel.step_size`: the RK4 step of an operating point;
* optional capabilities, :meth:`~ReducerModel.monodromy` (the tangent map of the RK4
  step, for Floquet and Benettin): a model without them raises ParameterError.

A third model is one new module: a subclass of :class:`ReducerModel` with its kernels,
registered with :func:`register_model` (for the ``model="name"`` strings; an instance
can be passed wherever a name is accepted) and imported in ``sim_core.dynamics.models``.

How the interface is meant to grow (the open issues; none of this is implemented but standstill):

* **Speed that changes in time**, the excitation phase carried as a state: the model
  adds the phase (and, if wanted, the speed) to its state (``state_size``,
  ``state_names``) and its kernel evaluates the excitations at that phase (a table
  interpolated at the phase, or the Fourier series) instead of at the integer phase
  index ``k``; ``run`` keeps its signature (``k0`` and the returned ``k`` become the
  step count within the check interval) and ``parameters`` carries the speed profile
  as another array of the model's own tuple.
* **A step size that follows the speed**: :meth:`~ReducerModel.step_size` is the one
  place the step comes from (the Stepper starts a new time segment whenever it
  changes); a kernel whose step changes within a run reports the time it reached
  (another entry of the state), and the Stepper takes its time from there.
* **Standstill** (Omega_m = 0), done by the three models here (:meth:`ReducerModel.run_standstill`
  on the frozen rows of :meth:`ReducerModel.standstill_rows`); a model's step at rest comes
  from its :meth:`ReducerModel.natural_frequencies`.
* **Per-flank clearances and per-planet stiffness / transmission error**: the
  parameter tuple and the table are the model's own layout, so drive- and
  coast-flank clearances are more rows of the general model's per-planet array q, and
  per-planet stiffness or transmission-error series more entries of its (6, N) table
  block (per-planet stiffness series and phases already are); :class:`ModelSeries`
  has a planet axis, so the chunk and the result need no change.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Callable, ClassVar

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.params import Backlash, OperatingPoint, ReducerDynamics
from sim_core.validate import ParameterError

if TYPE_CHECKING:
    from sim_core.dynamics.schedule import PeriodPlan

__all__ = ["linear_system", "ModelParams", "ModelSeries", "EquilibriumProblem", "ReducerModel", "register_model", "resolve_model",
           "model_names"]

#: The parameter arrays a model's kernels take after the table, in the model's own layout.
ModelParams = tuple[np.ndarray, ...]


@dataclass(slots=True)
class ModelSeries:
    """Dimensionless coordinates and forces at a series of n states.

    Shaft arrays x_ms, v_ms, x_cw, v_cw, f_ms, f_cw are (n,); mesh arrays x_sp, v_sp,
    x_rp, v_rp and f_sp, f_rp (forces, elastic plus damping) are (n, P), P the planets
    the model resolves: 1 for the symmetric model (all planets alike; callers widen to N
    where they need N columns), N for the general one.  (Not frozen: it is built for
    every chunk, and a frozen dataclass costs five times as much to build.)
    """

    x_ms: np.ndarray
    v_ms: np.ndarray
    x_cw: np.ndarray
    v_cw: np.ndarray
    x_sp: np.ndarray
    v_sp: np.ndarray
    x_rp: np.ndarray
    v_rp: np.ndarray
    f_ms: np.ndarray
    f_cw: np.ndarray
    f_sp: np.ndarray
    f_rp: np.ndarray


@dataclass(frozen=True)
class EquilibriumProblem:
    """Static equilibrium of a model: Newton from ``y`` on the accelerations of ``rhs``
    (the odd entries of dy/dtau) against the displacements (the even entries), with the
    Jacobian ``jacobian`` (sim_core.dynamics.models.equilibrium)."""

    y: np.ndarray
    rhs: Callable[[np.ndarray], np.ndarray]
    jacobian: Callable[[np.ndarray], np.ndarray]


def linear_system(dyn: ReducerDynamics | None = None) -> ReducerDynamics:
    """``dyn`` (default: the paper's) without backlash, transmission error and flank data:
    the linear time-varying system of a model (sim_core.analysis.parametric: damping and the
    drive flank's TVMS kept; b = 0, so f(x, b) = x, Eq. 49, and E = 0, Eq. 48).  A model owns
    its linear system: each model's natural_frequencies (and the drive line's Jacobian tables)
    start from it."""
    d = dyn or ReducerDynamics()
    return replace(d, backlash=Backlash(0.0, 0.0), flanks=None,
                   transmission_error=replace(d.transmission_error, amplitude=0.0))


class ReducerModel(ABC):
    """One formulation of the torsional model (module docstring: what it provides and how
    the interface is meant to grow)."""

    name: ClassVar[str]
    #: whether :meth:`boundary_work` returns anything (the Stepper builds its per-step inputs only then)
    has_boundary_work: ClassVar[bool] = False

    # -- parameters and excitations ------------------------------------------
    @abstractmethod
    def parameters(self, dyn: ReducerDynamics, op: OperatingPoint) -> ModelParams:
        """The parameter arrays of :meth:`run` and :meth:`series` (ParameterError when
        ``dyn`` does not fit the model)."""

    @abstractmethod
    def excitation_at(self, dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
        """The excitation rows of the table at mesh-cycle phases (of planet 0)."""

    @abstractmethod
    def tables(self, dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
        """The table at the 2n + 1 half-step phases k / (2n) of one period."""

    # -- state -----------------------------------------------------------------
    @abstractmethod
    def state_size(self, dyn: ReducerDynamics) -> int:
        """Length m of the state vector (displacements even, velocities odd entries)."""

    @abstractmethod
    def state_names(self, dyn: ReducerDynamics) -> tuple[str, ...]:
        """Names of the m state entries."""

    # -- kernels -----------------------------------------------------------------
    @abstractmethod
    def run(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, k0: int, nsteps: int, dec: int,
            bound: float, out: np.ndarray) -> tuple[int, int, int]:
        """Advance y in place nsteps RK4 steps from phase index k0 (sim_core.dynamics.kernels.sym_run):
        every dec-th state to out (which may have 0 rows), the state checked against
        ``bound`` once per period and at the end; returns (status, steps done, phase index)."""

    @abstractmethod
    def series(self, Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, prm: ModelParams) -> ModelSeries:
        """Coordinates and forces at the states Y (n, m) and phase indices kidx (n,)."""

    @abstractmethod
    def stiffness(self, kidx: np.ndarray, tab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(kappa_sp, kappa_rp), each (n, P) like the mesh arrays of :class:`ModelSeries`:
        the mesh stiffness / k_es at the phase indices kidx (n,)."""

    @abstractmethod
    def equilibrium_problem(self, dyn: ReducerDynamics, op: OperatingPoint) -> EquilibriumProblem:
        """Start, residual and Jacobian of the static equilibrium (mean stiffness, no TE)."""

    def step_size(self, op: OperatingPoint, steps_per_period: int) -> float:
        """The dimensionless RK4 step: h = T_ex / n = 2 pi / (Omega_m n) (the kernels
        compute the same expression from p)."""
        return 2 * np.pi / (op.omega_m * steps_per_period)

    def static_state(self, dyn: ReducerDynamics, op: OperatingPoint) -> np.ndarray | None:
        """The static state when the model has it in closed form around a Newton solve of
        its own (the drive line); None: sim_core.dynamics.models.equilibrium solves
        :meth:`equilibrium_problem`."""
        return None

    @abstractmethod
    def natural_frequencies(self, dyn: ReducerDynamics) -> np.ndarray:
        """Natural frequencies w_i / w_d (ascending) of the linear system with the mean
        stiffness: the step bound of a schedule uses the highest.  Each model gives its own
        (the symmetric one: sim_core.dynamics.models.symmetric.mean_frequencies)."""
        ...

    def boundary_work(self, A: np.ndarray, dt_s: np.ndarray, omega_m: np.ndarray,
                      dyn: ReducerDynamics) -> dict[str, float] | None:
        """What a model's boundaries did over the steps A (steps, m) of lengths dt_s [s] at the
        speeds omega_m (steps,) (the drive line: the tyre's work on the road and its mean
        force); None where the boundaries are constant torques (the paper's)."""
        return None

    def windup(self, A: np.ndarray, kidx: np.ndarray, tab: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(D, D') at the states A (n, m), phase indices kidx: the motor's line displacement
        ahead of i times the wheel's, D = X_ms + X_sp + X_rp + e_sp + e_rp + 2 X_cw (/ b_d; R_s
        theta_m - 2 R_c theta_w), and its rate (h the step, for the rate of the excitation's
        error); the symmetric model's layout (A's first 8 columns, table columns 2 and 3)."""
        e = tab[2 * kidx, 2] + tab[2 * kidx, 3]
        up = 2 * kidx + 1
        dn = np.where(kidx > 0, 2 * kidx - 1, tab.shape[0] - 2)  # the table is periodic: row 2n is row 0
        de = (tab[up, 2] + tab[up, 3] - tab[dn, 2] - tab[dn, 3]) / h if h > 0 else np.zeros(kidx.size)
        d = A[:, 0] + A[:, 2] + A[:, 4] + e + 2.0 * A[:, 6]
        v = A[:, 1] + A[:, 3] + A[:, 5] + de + 2.0 * A[:, 7]
        return d, v

    def wheel_deviation(self, A: np.ndarray, dyn: ReducerDynamics) -> tuple[np.ndarray, np.ndarray] | None:
        """The wheel's (hub's) angle [rad] and speed [rad/s] ahead of the no-slip rotation at
        the states A; None: the wheel is the rotation the excitation follows (the paper's)."""
        return None

    def motor_torque_nm(self, A: np.ndarray, reference_nm: np.ndarray, dyn: ReducerDynamics) -> np.ndarray:
        """The motor's torque [N m] at the states A: the reference (the paper's constant torque)."""
        return reference_nm

    def standstill_rows(self, tab: np.ndarray, k: int) -> np.ndarray:
        """The frozen table of :meth:`run_standstill`: row 2k of ``tab`` three times (the
        step's start, middle and end), the imposed transmission error's entries zeroed (it
        does not accelerate at rest); the symmetric layout (columns 2 and 3), the general
        model overrides it for its (12, N) rows."""
        row = np.array(tab[2 * k])
        row[2:4] = 0.0
        return np.ascontiguousarray(np.repeat(row[None, :], 3, axis=0))

    # -- optional capabilities ---------------------------------------------------
    def run_schedule(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, plan: PeriodPlan,
                     dyn: ReducerDynamics, bound: float, out: np.ndarray) -> tuple[int, int]:
        """Advance y through the periods of ``plan`` (sim_core.dynamics.schedule), n_per steps each on
        ``tab`` (sim_core.dynamics.kernels.sym_run_periods); every step to out; returns (status,
        periods done). Not every model follows a schedule."""
        raise ParameterError("model", self.name,
                             "a model that follows a schedule ('symmetric', 'general', 'driveline')")

    def run_standstill(self, y: np.ndarray, row: np.ndarray, prm: ModelParams, h: float,
                       motor_torque_nm: np.ndarray, wheel_torque_nm: np.ndarray, dyn: ReducerDynamics, bound: float,
                       out: np.ndarray) -> tuple[int, int]:
        """Advance y one step of h per entry of the torques (each step's, at its middle) with
        the mesh at rest on the excitation row ``row`` (3, k) (Stepper.advance_standstill);
        every step to out; returns (status, steps done)."""
        raise ParameterError("model", self.name, "a model with standstill ('symmetric', 'general', 'driveline')")

    def monodromy(self, y0: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int,
                  periods: int) -> tuple[np.ndarray, np.ndarray]:
        """State after ``periods`` periods from phase 0 and the derivative of the RK4 map
        over them (the tangent map); not every model has one."""
        raise ParameterError("model", self.name, "a model with a tangent map (the symmetric model)")

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


_REGISTRY: dict[str, ReducerModel] = {}


def register_model(model: ReducerModel) -> ReducerModel:
    """Make ``model`` available under ``model.name`` (the strings the API accepts)."""
    _REGISTRY[model.name] = model
    return model


def model_names() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def resolve_model(model: str | ReducerModel) -> ReducerModel:
    """The model object of a name ('symmetric', 'general') or the object itself."""
    if isinstance(model, ReducerModel):
        return model
    if isinstance(model, str) and model in _REGISTRY:
        return _REGISTRY[model]
    raise ParameterError("model", model, " or ".join(repr(n) for n in _REGISTRY))
