"""Offline replay of a twin recording: an analysis report, or the messages published again.

    wear-reducer replay RUN.mcap [--out DIR]                 # PNG figures + report.md
    wear-reducer replay RUN.mcap --play [--rate X] [--topics T ...]   # like ros2 bag play
    replay logs/run1            # the console script; a recording folder (its *.mcap files) works too

A compatibility module: the code lives in the package :mod:`wear_reducer.recording`
(fields, decode, read, figures, report, play, cli) and in :mod:`sim_core.analysis`
(windows, spectrum).  This module re-exports the names that were defined here, and stays
the ``replay`` subcommand's entry point (``wear_reducer.replay:register``), the ``replay``
console script (``wear_reducer.replay:main``) and ``python -m wear_reducer.replay``.
"""

# ruff: noqa: F401 - the imports not in __all__ are the names other modules, tests and benchmarks import
# from here (the re-exports of a compatibility module).
from __future__ import annotations

import sys

from wear_reducer.recording import PROG
from wear_reducer.recording.cli import main, register, run
from wear_reducer.recording.decode import _FAST_FIELDS, _FastCdr, fast_decoder, make_decoder
from wear_reducer.recording.fields import (
    MESHES,
    MOTION_NAMES,
    T_FORCES,
    T_LOAD,
    T_LYAP,
    T_POINCARE,
    T_POINCARE_BATCH,
    T_STATE,
    T_WEAR,
    TWIN_TYPES,
    forces_fields,
    lyapunov_fields,
    poincare_batch_fields,
    poincare_fields,
    stamp_seconds,
    state_fields,
    tvms_curve,
    wear_fields,
    wear_load_fields,
)
from wear_reducer.recording.play import play
from wear_reducer.recording.read import (
    MCAP_MAGIC,
    ChannelDesc,
    FileReport,
    Recording,
    ReplayError,
    TwinData,
    decode_twin,
    read_recording,
)
from wear_reducer.recording.report import sliding_mle, spectra, write_report

__all__ = [
    "ReplayError",
    "Recording",
    "read_recording",
    "TwinData",
    "write_report",
    "play",
    "register",
    "main",
    "state_fields",
    "forces_fields",
    "wear_fields",
    "lyapunov_fields",
    "poincare_fields",
    "stamp_seconds",
    "tvms_curve",
]


def __getattr__(name: str):
    """``carrier_frequency`` (now sim_core.analysis.spectrum's) on first use: importing sim_core.analysis
    loads scipy and numba, which reading a recording or playing it does not need."""
    if name == "carrier_frequency":
        from sim_core.analysis.spectrum import carrier_frequency

        return carrier_frequency
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


if __name__ == "__main__":
    sys.exit(main())
