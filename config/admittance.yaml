# Admittance controller of one UR10e (paper §4, eqs 31-34). Loaded by dual_grasp.control.load_gains().
# Every key is required; unknown keys are errors. SI units. Each key's type and range is declared in
# dual_grasp/control/gains.py (GAINS): masses, times and thresholds > 0, damping and stiffness >= 0.

translational:                    # eq 31a, in the palm frame F_j (x, y tangential, z = palm normal)
  M: [200.0, 200.0, 50.0]         # kg, virtual mass M_t (eq 33a)
  D: [2400.0, 2400.0, 3600.0]     # N s/m, virtual damping D_t (eq 33c)
  K: [500.0, 500.0, 100.0]        # N/m, virtual stiffness K_t (eq 33e)
rotational:                       # eq 31b with the quaternion stiffness of eq 32, palm frame
  M: [15.0, 15.0, 15.0]           # kg m^2, virtual inertia M_r (eq 33b)
  D: [1200.0, 1200.0, 1200.0]     # N m s/rad, virtual damping D_r (eq 33d)
  K: [400.0, 400.0, 400.0]        # N m/rad, virtual stiffness K_r (eq 33f)
pose_feedback: 20.0               # 1/s, gain on (commanded - measured) palm pose added to the commanded
                                  #   twist: a velocity interface integrates tracking error, this removes it
presqueeze_time: 3.0              # s, pre-squeeze phase before s = 0 (paper §5.3): ramp, then settle
squeeze_ramp_time: 2.0            # s, smooth ramp of the internal force 0 -> f_p(0) at its start
release_time: 1.0                 # s, smooth ramp of the internal force to 0 on release
stale_timeout: 0.020              # s, a joint-state or wrench input older than this aborts (fault)
start_tolerance: [0.005, 0.05]    # [m, rad], palm pose error allowed when the pre-squeeze starts
slip_ratio: 1.0                   # 1, measured |f_T| / (mu |f_N|) above which a palm counts as slipping
detect_time: 0.05                 # s, slip (ratio above slip_ratio) or crushing lasting this long triggers a stop
crush_margin: 5.0                 # N, measured internal force above the plan's fp_max + this is crushing:
                                  #   stop the path and ease the squeeze to the static holding minimum
ft_cutoff: 40.0                   # Hz, first-order low-pass on both F/T readings (noise 1 N -> 0.5 N);
                                  #   its 4 ms delay adds to the driver's 4 ms latency + 10 ms lag (docs/control.md)
tool_mass: 0.3                    # kg, palm + pad below each F/T sensor: the sensor reads the contact force minus
                                  #   this times the palm's acceleration (2 N at 6 m/s^2); the planned acceleration
                                  #   times this is added back (0: off). Weigh the palm, or take it from CAD
halt_time: 0.3                    # s, fail-safe stop (partner or robot fault): the plan clock ramps linearly to
                                  #   rest in this, as a UR protective stop brakes (stop_time of the fake hardware)
partner_timeout: 0.02             # s, the other controller silent this long (its 500 Hz commands and its state) is
                                  #   a fault: its arm keeps the last command (20 ms: 0.7 mm slip, 50 ms: 24 mm)
handback_delay: 0.02              # s, the right controller stops a silent left arm only after partner_timeout + this
                                  #   (the left one at once): two controllers stalled together must not stop each
                                  #   other's arms, or the box falls (docs/robustness.md row 13)
tare_tolerance: 1.0               # N, F/T force at rest after zero_ftsensor farther than this from the expected
                                  #   palm load (0: zeroed at rest) -> tared in software from the rest mean
rest_limit: 12.0                  # N, ... farther than this -> the pre-squeeze is refused (payload, TCP, sensor)
sign_force: 2.0                   # N, pre-squeeze: a palm measuring its normal force below -this is a sign fault
