# 6d1: translation plus rotation (the paper's Fig 7(b) spirit). From r = (0.6, 0, 0.40) m, theta = 0
# (gravity tangential at the start, so f_p(0) is the static minimum) the box rises over a vertical
# arc across the grasp axis y while it tilts: up to ~34 deg about x (nose up/down, which turns
# gravity partly onto the palm normal) and ~24 deg about y (about the grasp axis: pure contact
# torsion), then settles back to theta = 0 at the start pose.
# Rotation about z_0 is kept within ~5 deg: turning the palm normal towards a shoulder axis drives
# that arm's q5 to 0 (wrist singularity), see config/scene.yaml.
# How made: 7 hand-placed control points (degree 4, clamped uniform knots), two zero-angle points at
# each end so theta and theta' vanish there; checked with track_ik for both arms (test_model_paths.py).
# Length ~0.87 m; joint-speed-only estimate: |r'|max ~0.5 m/s, |omega|max ~1.2 rad/s.
name: 6d1
degree: 4
position_control_points:          # m, F_0
  - [0.60, 0.00, 0.40]
  - [0.60, 0.12, 0.45]
  - [0.55, 0.22, 0.62]
  - [0.55, 0.00, 0.72]
  - [0.60, -0.22, 0.62]
  - [0.60, -0.12, 0.45]
  - [0.60, 0.00, 0.40]
angle_control_points:             # rad, XYZ Euler
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
  - [0.7, 0.3, 0.1]
  - [0.8, -0.4, 0.12]
  - [-0.3, -0.6, -0.1]
  - [0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0]
knots: null                       # clamped uniform
