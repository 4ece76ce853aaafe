"""Figures equivalent to the paper's, one module per group, each a function from results to files."""
