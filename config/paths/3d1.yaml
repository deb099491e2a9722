# 3d1: pure translation (theta = 0 throughout, so gravity stays tangential to the palms).
# A vertical loop in front of the robots (y-z plane, x 0.52-0.61 m): from the start pose
# r = (0.6, 0, 0.40) m straight up, over a sharp crest at y ~ +0.18 m, z ~ 0.74 m, down to
# z ~ 0.40 m, across to the left side, up to a second crest at y ~ -0.15 m, z ~ 0.66 m and back
# down to the start. Length 1.36 m. In the spirit of the paper's Fig 7(a).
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
#   limit_surface constant: |rd| 0.52 |rdd| 3.99 t_e 4.29 f_p 32.0 | variable: 0.54 3.95 4.29
#   paper         constant: |rd| 0.53 |rdd| 4.00 t_e 4.28 f_p 24.0 | variable: 0.54 3.95 4.30
#   (paper's Table 1/2: 0.5, 3.6-3.9, t_e 4.86-4.93; our t_e is shorter: the path is <= 1.5 m)
name: 3d1
degree: 4
position_control_points:          # m, F_0
  - [0.600, 0.000, 0.400]
  - [0.587, 0.005, 0.569]
  - [0.630, 0.171, 0.746]
  - [0.585, 0.185, 0.732]
  - [0.625, 0.220, 0.748]
  - [0.567, 0.162, 0.391]
  - [0.487, -0.210, 0.375]
  - [0.546, -0.156, 0.668]
  - [0.597, -0.126, 0.553]
  - [0.600, 0.000, 0.400]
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
