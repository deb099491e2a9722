# 6d1: translation plus rotation (the paper's Fig 7(b) spirit). From r = (0.6, 0, 0.40) m,
# theta = 0 (gravity tangential at the start, so f_p(0) can be the static minimum), a y-z loop
# like 3d1's (crests at z ~ 0.72 m, y from -0.13 to +0.20 m, x 0.57-0.66 m) while the box turns
# mainly about the grasp axis y (+26 deg on the right half, -37 deg on the left half: contact
# torsion) with up to 9 deg about x, and settles to theta = 0 at the start pose.
# Rotation about z_0 stays within 2 deg (turning the palm normal towards a shoulder axis drives
# that arm's q5 to 0, a wrist singularity; see config/scene.yaml). Length 1.34 m.
# How made (all four shipped paths, issue 3): a hand-placed seed polygon (sharp crests: 2-3
# nearly coincident control points, where the centripetal acceleration points down or along x,
# the directions friction pays least for), then a local random search on the control points
# (one point moved per trial, ~150 trials, seed fixed) scoring the planner's Table 1 maxima at
# default settings against the paper's (constant f_p, uniform grid while searching); a trial
# was rejected unless both arms track the home IK branch with manipulability >= 0.05 and joint
# steps <= 0.05 rad on 1001 points (test/test_model_paths.py), 0.85 <= length <= 1.5 m.
# Degree 4, clamped uniform knots, theta(0) = 0 (gravity tangential at the start).
# Figures: benchmarks/paper_tables.py (default settings: N = 40, free switching times, k1 = 10,
# k2 = 0.01), m/s, m/s^2, rad/s, rad/s^2, s, N; see docs/planner.md.
#   limit_surface constant: |rd| 0.54 |rdd| 3.87 |w| 0.99 |wd| 7.02 t_e 4.28 | variable: same to 0.01
#   paper         constant: |rd| 0.54 |rdd| 3.88 |w| 0.99 |wd| 7.03 t_e 4.29 | variable: same to 0.01
#   (paper's Table 1/2: 0.6, 4.5, 1.1, 7.3-7.4, t_e 6.65; our t_e is shorter: the path is <= 1.5 m)
name: 6d1
degree: 4
position_control_points:          # m, F_0
  - [0.600, 0.000, 0.400]
  - [0.540, 0.209, 0.491]
  - [0.606, 0.211, 0.688]
  - [0.606, 0.179, 0.717]
  - [0.650, 0.203, 0.743]
  - [0.650, 0.205, 0.429]
  - [0.684, -0.156, 0.364]
  - [0.550, -0.149, 0.729]
  - [0.600, -0.101, 0.548]
  - [0.600, 0.000, 0.400]
angle_control_points:             # rad, XYZ Euler
  - [0.000, 0.000, 0.000]
  - [0.192, 0.329, 0.024]
  - [0.150, 0.500, 0.030]
  - [0.150, 0.500, 0.030]
  - [0.028, -0.164, -0.008]
  - [0.000, -0.100, 0.000]
  - [-0.080, -0.350, -0.050]
  - [0.033, -0.853, -0.037]
  - [-0.115, -0.514, -0.002]
  - [0.000, 0.000, 0.000]
knots: null                       # clamped uniform
