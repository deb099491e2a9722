# 3d2: pure translation (theta = 0 throughout, so gravity stays tangential to the palms).
# A 3D figure-of-eight-like sweep from r = (0.6, 0, 0.45) m: forward and down to the right,
# back across to the left while rising to z 0.6 m, forward again and home. It mixes depth (x),
# sideways (y, the grasp axis) and height (z) moves with tighter bends than 3d1, in the spirit of
# the paper's Fig 7(a) (its 3D2 motion is the faster one: Table 1 0.7 m/s, 4.5 m/s^2).
# How made: 8 hand-placed control points (degree 4, clamped uniform knots), checked with
# dual_grasp.model.kinematics.track_ik for both arms on a 1001-point grid (test_model_paths.py).
# Length ~1.15 m; a joint-speed-only estimate (1.05 rad/s) gives |r'|max ~0.7 m/s.
name: 3d2
degree: 4
position_control_points:          # m, F_0
  - [0.60, 0.00, 0.45]
  - [0.75, 0.05, 0.45]
  - [0.75, 0.20, 0.30]
  - [0.45, 0.20, 0.35]
  - [0.45, -0.20, 0.60]
  - [0.75, -0.20, 0.60]
  - [0.70, -0.05, 0.45]
  - [0.60, 0.00, 0.45]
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
