# Estimate of the largest Lyapunov exponent (MLE) of the reducer's motion.

string UNITS_PER_SECOND="1/s"
string UNITS_PER_PERIOD="1/T_ex"
string METHOD_ROSENSTEIN="rosenstein"
string METHOD_TANGENT_SPACE="tangent_space"
uint8 MOTION_UNKNOWN=0
uint8 MOTION_PERIODIC=1
uint8 MOTION_QUASI_PERIODIC=2
uint8 MOTION_CHAOTIC=3
uint8 MOTION_DIVERGED=4

std_msgs/Header header           # stamp: simulation time at the end of the window; frame_id unused
float64 value                    # unit given by `units`: 1/s (SI, the default) or 1/T_ex
string units                     # no unit; UNITS_PER_SECOND or UNITS_PER_PERIOD
float64 window_duration          # s, simulation time covered by the estimate's window
uint32 window_samples            # [1] samples in the window
string method                    # no unit; METHOD_ROSENSTEIN (model-free) or METHOD_TANGENT_SPACE (ground truth)
string signal                    # no unit; which stream was analysed, e.g. "sun_planet_displacement[0]"
uint32 embedding_dimension       # [1] delay-embedding dimension (0 for tangent space)
float64 embedding_delay          # s, delay-embedding lag (0 for tangent space)
float64 fit_quality              # [1] R^2 of the divergence-curve fit in [0, 1] (NaN when not applicable)
uint8 motion_class               # no unit; one of MOTION_*
uint32 period                    # [1] period-n of a periodic motion in excitation periods (0 if not periodic)
# Appended in format 3 (the verdict from all the evidence, sim_core.analysis.verdict):
uint8 MOTION_TRANSIENT=5
string METHOD_ROSENSTEIN_KANTZ="rosenstein+kantz"
float64 value_low                # unit given by `units`; lower end of the exponent's confidence interval (NaN if none)
float64 value_high               # unit given by `units`; upper end of the interval (NaN if none)
float64 second_value             # unit given by `units`; the second model-free estimator's value (Kantz; NaN if not run)
bool estimators_agree            # no unit; the two estimators agree (within 25 %), required for MOTION_CHAOTIC
uint8 window_motion_class        # no unit; MOTION_* of this window alone; motion_class is it after hysteresis
string verdict                   # no unit; the window's label: "period-n", "converging", "quasi-periodic", "chaotic", "transient", "unknown", "diverged"
string reason                    # no unit; the evidence behind the verdict, in words
float64 zero_one_k               # [1] K of the 0-1 test on the Poincare sequence (NaN if not computed)
float64 poincare_spread          # [1] largest return distance of the detected (or best) period relative to the attractor's size
float64 contraction_per_period   # [1] d ln(return distance) / d period (negative: converging; NaN if not computed)
uint32 poincare_points           # [1] Poincare points the verdict used (after a model change: those since it, settled)
