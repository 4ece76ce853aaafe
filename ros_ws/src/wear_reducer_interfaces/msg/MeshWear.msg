# Wear summary, stiffness and backlash of one mesh (used inside WearState).
# SI units (REP 103).

string MESH_SUN_PLANET="sun_planet"
string MESH_PLANET_RING="planet_ring"

string mesh                      # no unit; MESH_SUN_PLANET or MESH_PLANET_RING
int32 planet_index               # [1] planet 0..N-1, or -1 when all planets wear alike
float64 driver_wear_mean         # m, mean wear depth of the driving flank along the contact path
float64 driver_wear_max          # m, largest wear depth of the driving flank
float64 driven_wear_mean         # m, mean wear depth of the driven flank along the contact path
float64 driven_wear_max          # m, largest wear depth of the driven flank
float64 gap_mean                 # m, mean of h_driver + h_driven over the contact path
float64 mean_stiffness           # N/m, mean time-varying mesh stiffness over one mesh cycle
float64[] stiffness_harmonic_amplitude  # N/m, amplitudes k_u of harmonics u = 1..n of the mesh stiffness
float64[] stiffness_harmonic_phase      # rad, phases phi_u of those harmonics (reference: pitch-point passage)
float64 backlash                 # m, half clearance b + h_driver + h_driven (mean over the contact path)
float64 coast_driver_wear_mean   # m, mean wear depth of the driver's flank in coast contact (negative mesh force); 0: unworn
float64 coast_driver_wear_max    # m
float64 coast_driven_wear_mean   # m, the same for the driven gear's flank in coast contact
float64 coast_driven_wear_max    # m
# Per flank (the per-flank coupling, docs/model.md "Flanks"; NaN means and empty arrays when
# not computed).  Harmonics on the clock of the stiffness harmonics above (the drive
# flank's pitch-point passage; the coast pitch passage, half a mesh cycle later, applied).
float64 coast_mean_stiffness                 # N/m, the coast flank's mean stiffness (potential energy method, unscaled like mean_stiffness)
float64[] coast_stiffness_harmonic_amplitude # N/m
float64[] coast_stiffness_harmonic_phase     # rad
float64 drive_error_mean                     # m, mean unloaded profile error of the drive flank (stiffness-weighted worn gap)
float64[] drive_error_harmonic_amplitude     # m
float64[] drive_error_harmonic_phase         # rad
float64 coast_error_mean                     # m, the same for the coast flank
float64[] coast_error_harmonic_amplitude     # m
float64[] coast_error_harmonic_phase         # rad
