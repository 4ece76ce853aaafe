"""The reducer models as objects: what the integrator asks of a model
(:class:`~sim_core.dynamics.models.base.ReducerModel`) and the two models,
:data:`SYMMETRIC` (:class:`SymmetricModel`) and :data:`GENERAL` (:class:`GeneralModel`).

Modules:

* ``base``           What a reducer model is to the integrator: the interface the symmetric and the general model ...
* ``driveline``      The symmetric reducer in a vehicle's drive line: hub, tyre belt on the sidewall, tyre-road ...
* ``equilibrium``    Static equilibrium of a reducer model: Newton on the model's own right-hand side
* ``general``        The general model: N independent planets, each with its own stiffness series, backlash and ...
* ``symmetric``      The symmetric model: N identical planets meshing in phase, the paper's 8-state vector (X_ms, ...

The public API keeps accepting the strings ``model="symmetric"`` / ``model="general"``
(:func:`resolve_model` maps them to these objects); a model object is accepted too.
A third model is one new module beside these two that registers itself with
:func:`register_model` (for its name; an instance works without), imported below.
"""

from __future__ import annotations

from sim_core.dynamics.models.base import (
    EquilibriumProblem,
    ModelParams,
    ModelSeries,
    ReducerModel,
    model_names,
    register_model,
    resolve_model,
)
from sim_core.dynamics.models.symmetric import SYMMETRIC, SymmetricModel  # registered first: the default, named first in messages

# isort: split
from sim_core.dynamics.models.general import GENERAL, GeneralModel

# isort: split
from sim_core.dynamics.models.driveline import DRIVELINE, DriveLineModel

__all__ = [
    "ReducerModel",
    "ModelParams",
    "ModelSeries",
    "EquilibriumProblem",
    "SymmetricModel",
    "GeneralModel",
    "SYMMETRIC",
    "GENERAL",
    "DriveLineModel",
    "DRIVELINE",
    "register_model",
    "resolve_model",
    "model_names",
]
