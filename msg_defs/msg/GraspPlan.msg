# A time- and force-optimal dual-arm grasp plan (dual_grasp.planning.plan.Plan), sampled on a
# uniform time grid (period <= 4 ms). It carries everything a controller needs to execute the
# plan and everything needed to write the same plan.json back (schema dual_grasp.plan/1).
# Frames follow the paper: F_0 world (z up), F_b object frame at the box COM B,
# F_l contact frame of the left palm (z_l = left palm pushing direction).

# stamp = the time at which s = 0 is executed; frame_id = "world" (F_0)
std_msgs/Header header

string motion                # motion / path name, e.g. "6d1"
string fp_mode               # "constant" | "variable": squeeze f_p held constant or optimised
string friction_model        # "paper" | "limit_surface"
float64 t_e                  # s, motion duration
float64 objective            # value of the cost (paper eq 29a)

# solver statistics
string solver_name           # e.g. "ipopt"
string solver_status         # solver return status
bool solver_success          # true if the solver converged
int32 iterations             # solver iterations
float64 solve_time           # s, wall time of the solve
float64 build_time           # s, wall time to build the problem
int32 intervals              # control intervals of the transcription
float64 t_lb                 # s, lower bound on t_e (jerk-free problem); NaN when not computed

# scene parameters the plan was made with (plan.json "params")
float64 mass                 # kg, object mass
float64[9] inertia           # kg m^2, inertia about B in F_b, 3x3 row-major
float64 mu                   # 1, palm-object friction coefficient
float64 mu_star              # 1, friction coefficient used in planning (safety factor applied)
float64 contact_radius       # m, palm disc radius R
float64 width                # m, object width between palms w_b
float64 e_x                  # m, contact centre offset along x_l (eq 16)
float64 e_y                  # m, contact centre offset along y_l (eq 16)
float64[9] r_bl              # 1, R_bl (columns = F_l axes in F_b), 3x3 row-major
float64 fp_min               # N, lower bound of the squeeze f_p
float64 fp_max               # N, upper bound of the squeeze f_p
float64[6] qd_max            # rad/s, joint velocity limits (same for both robots)
float64[2] u_max             # [s^-3, N s^-3], bounds on the jerks sddd and fpdd
float64 k1                   # 1/N, weight of the squeeze f_p in the cost (eq 29a)
float64 k2                   # weight of the jerk term u^T u in the cost (eq 29a), per unit of u^2
float64 g                    # m/s^2, gravity magnitude

# robot frames
geometry_msgs/Pose left_base     # left robot base in F_0
geometry_msgs/Pose left_tool     # left flange (tool0) -> palm frame
geometry_msgs/Pose right_base    # right robot base in F_0
geometry_msgs/Pose right_tool    # right flange (tool0) -> palm frame

string path_yaml             # the path YAML content (name, degree, control points, knots)
string extras_json           # Plan.extras as a JSON object ("" = none)

# samples on the uniform grid; every array has n entries (or 3n, flattened row-major)
float64[] time_from_start    # s, time of each sample from the execution start (header.stamp)
float64[] s                  # 1, path parameter in [0, 1]
float64[] sd                 # 1/s, ds/dt
float64[] sdd                # 1/s^2
float64[] sddd               # 1/s^3
float64[] f_p                # N, squeeze (internal normal force)
float64[] fpd                # N/s
float64[] fpdd               # N/s^2
geometry_msgs/Pose[] object_poses    # COM position r (m) and orientation of F_b, both in F_0
geometry_msgs/Twist[] object_twists  # linear: COM velocity (m/s); angular: omega (rad/s); F_0
geometry_msgs/Accel[] object_accels  # linear: COM acceleration (m/s^2); angular: omega dot (rad/s^2); F_0
float64[] theta              # rad, XYZ Euler angles (R = Rx Ry Rz), 3n flattened [x0 y0 z0 x1 ...]
# joint positions (rad) and velocities (rad/s) of both robots; UR joint names prefixed
# left_/right_; points[i].time_from_start = time_from_start[i] rounded to ns
trajectory_msgs/JointTrajectory left_trajectory
trajectory_msgs/JointTrajectory right_trajectory

# contact forces and torsions
float64[] f_left             # N, left contact force projected on F_l (eq 11), 3n flattened
float64[] f_right            # N, right contact force projected on F_l (eq 11), 3n flattened
float64[] t_left_n           # N m, left torsion about the contact normal
float64[] t_right_n          # N m, right torsion about the contact normal
