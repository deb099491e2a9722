# 3d2: pure translation (theta = 0 throughout, so gravity stays tangential to the palms).
# A 3D loop from r = (0.6, 0, 0.45) m: up and towards the right robot to a crest at z ~ 0.72 m,
# down to z ~ 0.41 m at y ~ +0.2 m, across to the left while moving back in x (to 0.47 m), up to a
# second crest at y ~ -0.16 m, z ~ 0.72 m and home; it mixes depth (x), sideways (y, the grasp
# axis) and height (z) moves. Length 1.48 m; the faster of the 3D motions, as in the paper.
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
#   limit_surface constant: |rd| 0.66 |rdd| 4.21 t_e 4.22 f_p 32.7 | variable: 0.68 4.21 4.21
#   paper         constant: |rd| 0.65 |rdd| 4.21 t_e 4.24 f_p 24.4 | variable: 0.67 4.21 4.23
#   (paper's Table 1/2: 0.7, 4.5-4.6, t_e 5.44-5.47; our t_e is shorter: the path is <= 1.5 m)
name: 3d2
degree: 4
position_control_points:          # m, F_0
  - [0.600, 0.000, 0.450]
  - [0.532, 0.220, 0.677]
  - [0.701, 0.136, 0.721]
  - [0.589, 0.265, 0.631]
  - [0.623, 0.178, 0.698]
  - [0.512, 0.224, 0.387]
  - [0.584, -0.061, 0.372]
  - [0.426, -0.157, 0.760]
  - [0.475, -0.205, 0.768]
  - [0.600, 0.000, 0.450]
angle_control_points:             # rad, XYZ Euler
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
  - [0.000, 0.000, 0.000]
knots: null                       # clamped uniform
