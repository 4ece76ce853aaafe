"""Nonlinear analysis: Lyapunov exponents, spectra, Poincare sections, classification."""
