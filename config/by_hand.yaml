# Every node of a simulated grasp, started by hand (README, "Running the nodes by hand"): one file,
# one section per node name. Lockstep: the simulator steps when both controllers have answered, on
# sim time; the controllers step on each joint state, and their silence watchdog is off (the
# simulator waits for them). Start each node with `--ros-args --params-file config/by_hand.yaml`,
# the two controllers with `-r __node:=admittance_left` / `-r __node:=admittance_right`.
planner_node:
  ros__parameters:
    use_sim_time: true        # the plan's stamp (execution start) in sim time
    start_delay: 3.5          # s, >= the controllers' 3 s pre-squeeze
fake_hardware_node:
  ros__parameters:
    mode: lockstep            # "lockstep" | "realtime" (then use_sim_time false everywhere, watchdog true)
admittance_left:
  ros__parameters:
    side: left
    trigger: joint_states     # step on each hardware reading, on its stamp
    watchdog: false           # lockstep: the simulator waits for the controllers
admittance_right:
  ros__parameters:
    side: right
    trigger: joint_states
    watchdog: false
recorder:
  ros__parameters:
    output: runs/by_hand/run.mcap   # relative to the directory the recorder is started in
    use_sim_time: true              # log times in sim time, like the demo
