# The wear observer's estimate (reducer/wear_estimate, wear_observer_node; issue #15): from
# reducer/sensors only. The lost motion at torque reversals referred to the sun and the
# equivalent clearance along the lines of action backlash_sum = lost_motion x r_b,sun / 2
# (= b_sp + b_rp for identical in-phase planets), with an interval (sim_core.observer,
# docs/observer.md). observable false: reason says why; the numbers are then NaN.
# SI units (REP 103).

std_msgs/Header header           # stamp: simulation time of the window's last sample; frame_id unused
bool observable                  # no unit; false: not observable with these signals (see reason)
string reason                    # no unit; why not observable ("" when observable)
float64 window_start             # s, simulation time of the window's first sample
float64 lost_motion              # rad, lost motion at the motor (sun)
float64 backlash_sum             # m, equivalent clearance b_sp + b_rp
float64 backlash_sum_low         # m, interval lower end
float64 backlash_sum_high        # m, interval upper end
float64 level                    # [1], level of the interval (0.9: 90 %)
uint32 reversals                 # [1] torque reversals used
float64 mean_flank_wear          # m, implied mean flank wear (equal on every flank in the load path)
float64 compliance               # rad/(N m), the drive line's compliance referred to the motor
uint32 samples                  # [1] sensor samples used in the fit
string load_sharing              # no unit; "linear" (no planet joins inside the fitted torques), "unequal" (one does: the estimate is the loaded planets'), "unknown"
float64 stiffening               # [1] relative drop of the compliance across the fitted torque range
float64 stiffening_p             # [1] one-sided p value of that drop (half-cycle clustered)
float64 detectable_stiffening    # [1] the smallest drop this test could have resolved
float64 knee_torque_nm           # N m, where a planet takes load ("unequal"; NaN otherwise)
string advice                    # no unit; what to do about it ("" when nothing)
