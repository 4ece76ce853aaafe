# Condition indicators of one window of whole carrier revolutions (reducer/condition,
# condition_node; issue #15 item 5): the time-synchronous average of a sensor signal over the
# window's revolutions and the indicators of gear diagnostics on it (sim_core.condition,
# docs/condition.md, Eqs. C1-C11). Windows are cut in simulation time, on the carrier angle.
# SI units (REP 103).

std_msgs/Header header           # stamp: simulation time of the window's end; frame_id unused
string signal                    # no unit; "housing" (the ring transducer) or "dte" (motor angle - i x wheel angle)
string units                     # no unit; the signal's unit ("N" housing, "rad" DTE at the motor)
float64 window_start             # s, simulation time of the window's start
uint32 revolutions               # [1] carrier revolutions averaged
uint32 samples_per_revolution    # [1] points of the average's angle grid
float64 mesh_order               # [1] the mesh frequency in carrier orders (Z_r)
float64 rms                      # signal unit, RMS of the average about its mean (C5)
float64 crest_factor             # [1] peak / RMS (C6)
float64 kurtosis                 # [1] normalised fourth moment (C7)
float64 fm0                      # [1] peak-to-peak / sum of the mesh harmonics' amplitudes (C8)
float64 fm4                      # [1] kurtosis of the difference signal (C9)
float64 na4                      # [1] residual's fourth moment over the run's first window's variance squared (C10)
float64 energy_ratio             # [1] RMS of the difference signal / RMS of the regular signal (C11a)
float64 sideband_ratio           # [1] summed amplitude of the sidebands m Z_r +- 1..K / of the mesh harmonics (C11b)
float64 mesh_amplitude           # signal unit, amplitude of the first mesh harmonic in the average
