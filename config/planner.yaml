# ROS parameters of planner_node (dual_grasp.nodes.planner_node), read once at start-up:
#   planner_node --ros-args --params-file config/planner.yaml [-p name:=value]
#   ros2 run dual_grasp planner_node --ros-args --params-file config/planner.yaml
# A PlanGrasp request overrides each of these per call (empty / negative / 0 = use these).
# Its scene_yaml replaces the scene for one request; replan_at >= 0 re-plans from the last published plan.
planner_node:
  ros__parameters:
    scene_file: ""            # scene YAML (box, palms, friction, robots, limits); "" = shipped config/scene.yaml
    fp_mode: variable         # squeeze f_p: "variable" (optimised along the path) | "constant"
    friction_model: ""        # "limit_surface" | "paper"; "" = the scene's friction.model
    k1: -1.0                  # 1/N, weight of f_p in the cost (eq 29a); negative = scene weights.k1
    k2: -1.0                  # weight of u^T u in the cost (eq 29a); negative = scene weights.k2
    intervals: 0              # shooting intervals N of the OCP; 0 = planner default
    start_delay: 3.5          # s from the request to the execution start, for requests that leave it unset; >= the controllers' 3 s pre-squeeze
    max_iter: 1000            # IPOPT iteration limit; a solve that hits it answers success=false, publishes nothing
