"""Fixed-step RK4 integration of the reducer model: simulate, stream, sweep.

The names of the integrator, from the modules that hold them (this module re-exports
them, so ``from sim_core.integrate import ...`` keeps working):

* :mod:`sim_core.models`       the models as objects (:class:`~sim_core.models.SymmetricModel`,
  :class:`~sim_core.models.GeneralModel`): parameters, tables, kernels, state layout,
  equilibrium residual; ``model="symmetric"`` / ``"general"`` name them;
* :mod:`sim_core.tables`       per-period excitation tables (h = T_ex / n, the
  excitations read at the 2n half-step phases k / (2n) of the period);
* :mod:`sim_core.kernels`      the numba RK4 kernels: scalar runs, the batched sweep
  blocks, the tangent map and monodromy, forces series;
* :mod:`sim_core.simulate`     :func:`simulate` one operating point, time series +
  Poincare samples + forces in N;
* :mod:`sim_core.stepper`      :class:`Stepper` holds a state and advances k steps at a
  time (the operating point, stiffness and backlash may change between calls);
  :meth:`Stepper.advance_periods` returns the streaming :class:`sim_core.stream.Chunk`;
* :mod:`sim_core.sweep`        :func:`sweep` a batch of operating points (Omega_m,
  torques, backlash) in parallel, Poincare samples per point;
* :mod:`sim_core.equilibrium`  :func:`static_equilibrium` Newton on the model's RHS;
* :mod:`sim_core.divergence`   :class:`DivergenceError`: NaN, Inf or a displacement
  beyond IntegrationSettings.divergence_bound, checked once per excitation period,
  naming the parameters of the trajectory;
* :mod:`sim_core.stroboscopic` the stroboscopic map and its monodromy matrix.
"""

from __future__ import annotations

# Besides __all__, importable from here as before (the ``X as X`` imports are explicit
# re-exports): the block kernels bench/bench_dynamics.py times, the model objects, and
# the other module-level helpers of the one-file integrator this module was.
from .divergence import DivergenceError
from .divergence import divergence_params as divergence_params
from .equilibrium import static_equilibrium
from .kernels import _SHARED_ROWS as _SHARED_ROWS
from .kernels import BLOCK as BLOCK
from .kernels import PS_ROWS as PS_ROWS
from .kernels import _block_steps as _block_steps
from .kernels import _block_steps_shared as _block_steps_shared
from .kernels import _comb8 as _comb8
from .kernels import _gen_forces_series as _gen_forces_series
from .kernels import _gen_step as _gen_step
from .kernels import _lane_steps as _lane_steps
from .kernels import _lin8 as _lin8
from .kernels import _rows_shared as _rows_shared
from .kernels import _sane as _sane
from .kernels import _sane8 as _sane8
from .kernels import _sym_forces_series as _sym_forces_series
from .kernels import _sym_step as _sym_step
from .kernels import _tab_step as _tab_step
from .kernels import gen_run, sym_forces_series, sym_monodromy, sym_run, sym_step_tangent, sym_sweep_kernel
from .models import GENERAL as GENERAL
from .models import SYMMETRIC as SYMMETRIC
from .models import GeneralModel as GeneralModel
from .models import ReducerModel as ReducerModel
from .models import SymmetricModel as SymmetricModel
from .models import resolve_model as resolve_model
from .simulate import SimulationResult, simulate
from .simulate import _settings as _settings
from .stepper import Stepper
from .sweep import SweepResult, sweep
from .tables import _kappa as _kappa
from .tables import _phases as _phases
from .tables import gen_excitation_at, gen_tables, sym_excitation_at, sym_tables

_divergence_params = divergence_params

__all__ = [
    "DivergenceError",
    "SimulationResult",
    "SweepResult",
    "Stepper",
    "simulate",
    "sweep",
    "static_equilibrium",
    "sym_tables",
    "gen_tables",
    "sym_excitation_at",
    "gen_excitation_at",
    "sym_run",
    "gen_run",
    "sym_sweep_kernel",
    "sym_step_tangent",
    "sym_monodromy",
    "sym_forces_series",
]
