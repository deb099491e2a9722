# 6d2: translation plus rotation (the paper's Fig 7(b) spirit). From r = (0.6, 0, 0.45) m, theta = 0
# the box goes forward-right, up and back across to the left while it turns mainly about the grasp
# axis y (up to ~39 deg: contact torsion) with up to ~18 deg about x, then settles to theta = 0 at the
# start pose. Rotation about z_0 stays within ~5 deg (wrist singularity, see config/scene.yaml).
# How made: 7 hand-placed control points (degree 4, clamped uniform knots), two zero-angle points at
# each end so theta and theta' vanish there; checked with track_ik for both arms (test_model_paths.py).
# Length ~0.85 m; joint-speed-only estimate: |r'|max ~0.65 m/s, |omega|max ~1.5 rad/s.
name: 6d2
degree: 4
position_control_points:          # m, F_0
  - [0.60, 0.00, 0.45]
  - [0.70, 0.05, 0.45]
  - [0.75, 0.20, 0.55]
  - [0.50, 0.17, 0.67]
  - [0.45, -0.15, 0.50]
  - [0.65, -0.17, 0.40]
  - [0.60, 0.00, 0.45]
angle_control_points:             # rad, XYZ Euler
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [-0.4, 0.8, -0.1]
  - [0.35, 0.9, 0.15]
  - [0.45, -0.4, 0.1]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
knots: null                       # clamped uniform
