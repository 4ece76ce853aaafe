"""analysis/: what a trajectory or a model does: Poincare sections and bifurcation, the largest
Lyapunov exponent (Rosenstein, Kantz, tangent space), periodic orbits and Floquet multipliers,
parametric tongues, the 0-1 test and the motion verdict.  It reads models; no model imports it.

Modules:

* ``agreement``            How well a stream of live motion classes follows the ground truth
* ``bifurcation``          Poincare sections and bifurcation diagrams of any coordinate against any parameter
* ``classify``             Classification of an operating point (sweeps, figures, the reproduction)
* ``floquet``              Periodic orbits of the stroboscopic map, monodromy matrices and Floquet multipliers
* ``kantz``                Largest Lyapunov exponent of a scalar time series by Kantz's method
* ``live``                 The verdict of one analysis window, as the live analysis node takes it
* ``lyapunov``             Largest Lyapunov exponent of a scalar time series by Rosenstein's method
* ``lyapunov_estimate``    One verdict on the largest Lyapunov exponent from two model-free estimators
* ``parametric``           Parametric instability of the linear time-varying system: Floquet scans and tongues
* ``series_verdict``       The motion verdict of a bare time series: chaotic, not chaotic, or unknown
* ``spectrum``             Amplitude spectrum of a uniformly sampled coordinate (windowed FFT), and the mesh harmonics ...
* ``steady``               Is the operating point (quasi-)steady over an analysis window?
* ``tangent``              Largest Lyapunov exponent of the model by the tangent-space (Benettin) method
* ``verdict``              The motion verdict from all the evidence: Poincare sequence, 0-1 test, exponent
* ``windows``              Analyses of a recorded time series on windows: uniform resampling and a sliding-window MLE
* ``zero_one``             The 0-1 test for chaos (Gottwald & Melbourne), correlation method
"""
