"""sim_node's status words (its /diagnostics ``status`` and report_file), in one place for
the twin, the recorder's profile and the node itself."""

__all__ = ["ENDED", "ERRORS"]

#: statuses after which the integration does not go on: finished (duration_s reached),
#: diverged (the physics left its bounds), failed (readers did not come up), stalled (a wait
#: past stall_timeout_s)
ENDED = ("finished", "diverged", "failed", "stalled")
#: the ended statuses that are failures of the run
ERRORS = ("diverged", "failed", "stalled")
