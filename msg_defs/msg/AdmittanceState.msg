# State of one admittance controller (admittance_node, paper section 4), published at its rate.

uint8 IDLE=0                 # waiting for a plan
uint8 PRESQUEEZE=1           # ramping the squeeze before the motion starts
uint8 EXECUTING=2            # following the plan
uint8 HOLDING=3              # plan finished, holding the object
uint8 STOPPING=4             # decelerating to a stop
uint8 ABORTED=5              # stopped on a fault (see reason)
uint8 RELEASING=6            # opening the grasp

std_msgs/Header header       # stamp = time of the control step; frame_id = "world"
string side                  # "left" | "right"
uint8 state                  # one of the constants above
string state_name            # name of state, e.g. "EXECUTING"
string reason                # why the last transition happened ("" if none)
float64 s                    # 1, path parameter being executed
float64 f_p_desired          # N, planned squeeze at s
float64 f_p_estimated        # N, normal internal force estimated from V^+ h_{l,r} (eq 9)
geometry_msgs/Wrench internal_wrench_desired     # N, N m; planned internal wrench, F_l
geometry_msgs/Wrench internal_wrench_estimated   # N, N m; internal wrench from both palm wrenches, F_l
float64 f_n_left             # N, measured normal force of the left palm
float64 f_n_right            # N, measured normal force of the right palm
geometry_msgs/Vector3 pose_offset_position   # m, admittance position offset of this palm, F_0
geometry_msgs/Vector3 pose_offset_rotation   # 1, quaternion vector part epsilon of the orientation offset (eq 31b)
geometry_msgs/Twist commanded_twist          # m/s, rad/s; commanded palm twist, F_0
float64[6] commanded_qd      # rad/s, commanded joint velocities
float64 friction_ratio       # 1, measured |f_T| / (mu |f_N|), max of both palms
bool slip_detected           # true if friction_ratio exceeded its limit
