# dual_grasp scene: the box, the palms, friction, limits, cost weights and the two UR10e bases.
# Values are DESIGN.md's "Conventions" (paper: Di Leva et al. 2024, §5). SI units throughout.
# Loaded by dual_grasp.model.scene.load_scene(); every key is required, unknown keys are errors, except the
# optional uncertainty: section at the end.

box:
  size: [0.200, 0.122, 0.230]     # m, extent along x_b, y_b (grasp axis, = width w_b), z_b
  mass: 2.022                     # kg, m_b
  inertia: null                   # kg m^2, 3x3 about the COM B in F_b; null = uniform-density box
                                  #   (diag 0.01142, 0.01565, 0.00925 for the values above)
  com_offset: [0.03, 0.0]         # m, [e_x, e_y]: COM misalignment along x_l, y_l (eq 16)

contact:
  radius: 0.05                    # m, palm contact disc radius R (eqs 14-15)
  palm_thickness: 0.02            # m, flange (UR tool0) -> palm contact centre, along the flange z
  R_bl:                           # 1 (rotation), F_l axes (columns) in F_b; z_l = left pushing direction = +y_b
    - [1.0, 0.0, 0.0]
    - [0.0, 0.0, 1.0]
    - [0.0, -1.0, 0.0]

friction:
  mu: 0.5317                      # 1, static friction coefficient mu = tan 28 deg (inclined-plane test)
  safety_factor: 0.9              # 1, mu* = safety_factor * mu = 0.4785 in every check
  model: limit_surface            # "limit_surface" (coupled sliding + torsion) | "paper" (eqs 12c, 15 apart)

gravity: 9.81                     # m/s^2, g; gravity is [0, 0, -g] in F_0 (z up)

limits:
  fp_min: 5.0                     # N, lower prestress bound (eq 29f)
  fp_max: 50.0                    # N, upper prestress bound (eq 29f)
  u_max: [5.0, 5.0]               # [s^-3, N s^-3], bounds on the jerks of s and f_p (eq 29h)
  qd_max: [1.05, 1.05, 1.05, 1.05, 1.05, 1.05]        # rad/s, planner joint-speed limits (eq 29e, §5.2)
  qd_hw_max: [2.094, 2.094, 3.14, 3.14, 3.14, 3.14]   # rad/s, UR10e hardware joint-speed limits

weights:
  k1: 10.0                        # s/N, weight of f_p in the cost (eq 29a)
  k2: 0.01                        # s/(u unit)^2, weight of u^T u in the cost (eq 29a)

# The boxes a robust plan (dual-grasp plan --robust) must hold: optional, every key optional; a key left out
# is the value above (no tracking error). Ranges are [lowest, highest]; docs/planner.md "Robust plans".
uncertainty:
  mass: [1.8, 2.2]                # kg, m_b of the SKU's boxes; the inertia scales with the mass
  e_x: [0.02, 0.04]               # m, COM offset along x_l (eq 16): the fill sits off the palm centre
  e_y: [-0.01, 0.01]              # m, COM offset along y_l (eq 16)
  mu: [0.48, 0.5317]              # 1, friction coefficient, worn to new rubber; each box uses mu* = safety_factor * mu
  tracking_error: 0.05            # 1, the applied squeeze is f_p * (1 +/- this): the controllers' force error,
                                  #   covering the ur10e F/T sensors' common-mode calibration error

robots:
  # base: pose of each arm's DH frame 0 (UR base_link, z up) in F_0 = xyz [m] + rotation [1].
  # home_q: rad, shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3 (UR order); the IK
  # branch nearest home is the one followed along every path.
  left:
    base_xyz: [0.0, -0.75, 0.0]   # m
    rotation:                     # 1, base axes (columns) in F_0
      - [0.0, 1.0, 0.0]
      - [-1.0, 0.0, 0.0]
      - [0.0, 0.0, 1.0]
    home_q: [-1.06, -1.113, 1.397, -0.284, 0.511, 3.142]   # rad, IK branch 4 (see below)
  right:
    base_xyz: [0.0, 0.75, 0.0]    # m
    rotation:                     # 1, base axes (columns) in F_0
      - [0.0, -1.0, 0.0]
      - [1.0, 0.0, 0.0]
      - [0.0, 0.0, 1.0]
    home_q: [-2.081, -2.029, -1.397, -2.857, -0.511, 0.0]  # rad, IK branch 3 (see below)
  # Both homes hold the box at r = (0.6, 0, 0.45) m, theta = 0 (the paths start near there). They are
  # Cartesian mirror images: elbows up at z ~ 0.73 m, wrists outside the box at y ~ -/+0.35 m,
  # |sin q5| ~ 0.49, manipulability ~ 0.14. (The UR shoulder offset d4 makes the arm chiral, so the
  # mirror image is a different IK branch: left 4, right 3 in dual_grasp.model.kinematics order.)
  # Keep rotations about z_0 within ~0.3 rad of 0 near here: turning the palm normal onto the
  # shoulder axis drives q5 -> 0 (wrist singularity) for one of the two arms.
