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
