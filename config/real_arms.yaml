# Two real UR10e, each under its own UR ROS 2 driver in namespace left / right with tf_prefix left_ / right_
# (README, "Bring-up on two real UR10e"): the controllers, the planner and the recorder, one section per node
# name; no fake_hardware_node. The controllers read and write the drivers' own topics in those namespaces
# (/<side>/joint_states, /<side>/force_torque_sensor_broadcaster/wrench, /<side>/forward_velocity_controller/commands,
# /<side>/io_and_status_controller/zero_ftsensor: dual_grasp/topics.py), so nothing is remapped. Every node runs
# on the system clock, as the drivers stamp. Start each with `--ros-args --params-file config/real_arms.yaml`,
# the two controllers with `-r __node:=admittance_left` / `-r __node:=admittance_right`.
planner_node:
  ros__parameters:
    use_sim_time: false       # the plan's stamp (execution start) on the system clock, as the drivers stamp
    start_delay: 5.0          # s from a request to s = 0: the controllers' 3 s pre-squeeze and 2 s to spare
admittance_left:
  ros__parameters:
    side: left
    use_sim_time: false
    trigger: joint_states     # one step per driver cycle, on the driver's stamps
    watchdog: true            # zero velocity when a stream is silent for stale_timeout (config/admittance.yaml)
    wrench_sign: 1.0          # -1.0 if the driver publishes the wrench of the tool on the environment
admittance_right:
  ros__parameters:
    side: right
    use_sim_time: false
    trigger: joint_states
    watchdog: true
    wrench_sign: 1.0
recorder:
  ros__parameters:
    use_sim_time: false       # log times on the system clock
    output: runs/real/run.mcap  # relative to the directory the recorder is started in
