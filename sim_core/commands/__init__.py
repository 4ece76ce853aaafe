"""Subcommands of the ``wear-reducer`` CLI (one module each, see sim_core.cli)."""
