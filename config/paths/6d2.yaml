# 6d2: translation plus rotation (the paper's Fig 7(b) spirit). From r = (0.6, 0, 0.45) m,
# theta = 0: forward (x to 0.72 m) and up to z ~ 0.62 m towards the right robot, then back in
# depth to x ~ 0.30 m at z ~ 0.6 m and forward again to the start, while the box turns about the
# grasp axis y (+36 deg, then -29 deg) and about x (+14 deg, then -22 deg), settling to theta = 0
# at the start pose. Rotation about z_0 stays within 2 deg (wrist singularity, see
# config/scene.yaml). Length 1.22 m.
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
#   limit_surface constant: |rd| 0.62 |rdd| 3.80 |w| 0.97 |wd| 6.95 t_e 4.77 | variable: 0.56 3.89 0.98 6.43 4.77
#   paper         constant: |rd| 0.62 |rdd| 3.83 |w| 0.97 |wd| 6.91 t_e 4.78 | variable: 0.54 3.88 0.97 6.24 4.80
#   (paper's Table 1/2: 0.6, 4.3, 1.1, 6.6-6.7, t_e 6.71-6.76)
name: 6d2
degree: 4
position_control_points:          # m, F_0
  - [0.600, 0.000, 0.450]
  - [0.729, -0.078, 0.380]
  - [0.723, 0.232, 0.629]
  - [0.659, 0.121, 0.464]
  - [0.550, -0.021, 0.540]
  - [0.174, -0.066, 0.664]
  - [0.371, -0.105, 0.585]
  - [0.705, -0.091, 0.432]
  - [0.600, 0.000, 0.450]
angle_control_points:             # rad, XYZ Euler
  - [0.000, 0.000, 0.000]
  - [0.193, 0.117, -0.010]
  - [0.288, 0.724, 0.001]
  - [0.216, 0.573, 0.006]
  - [0.196, 0.611, 0.055]
  - [-0.484, -0.680, -0.009]
  - [-0.438, -0.635, 0.002]
  - [-0.010, 0.126, 0.007]
  - [0.000, 0.000, 0.000]
knots: null                       # clamped uniform
