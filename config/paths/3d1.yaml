# 3d1: pure translation (theta = 0 throughout, so gravity stays tangential to the palms).
# A closed vertical loop in front of the robots: from the start pose r = (0.6, 0, 0.40) m it moves
# towards the right robot along the grasp axis y, rises over the top (z 0.68 m), sweeps across to the
# left side and returns — the sideways legs load the palms' normal forces (r_z'' along z_l), the
# rising/falling legs the tangential ones. In the spirit of the paper's Fig 7(a).
# How made: 8 hand-placed control points (degree 4, clamped uniform knots), checked with
# dual_grasp.model.kinematics.track_ik for both arms on a 1001-point grid (test_model_paths.py).
# Length ~1.0 m; a joint-speed-only estimate (1.05 rad/s) gives |r'|max ~0.7 m/s. The planner may
# rescale the loop about the start point to match the paper's Table 1.
name: 3d1
degree: 4
position_control_points:          # m, F_0
  - [0.60, 0.00, 0.40]
  - [0.60, 0.12, 0.40]
  - [0.55, 0.25, 0.52]
  - [0.55, 0.15, 0.68]
  - [0.60, -0.10, 0.68]
  - [0.65, -0.25, 0.52]
  - [0.65, -0.12, 0.40]
  - [0.60, 0.00, 0.40]
angle_control_points:             # rad, XYZ Euler
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
knots: null                       # clamped uniform
