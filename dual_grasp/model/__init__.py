"""Math core: grasp model (eqs 1-16), B-spline path and XYZ Euler kinematics (17-22), UR10e kinematics.

Pure numpy/scipy + pinocchio, no ROS. Modules:

- ``scene``: ``load_scene``, ``scene_from_dict``, ``Scene``, ``RobotSetup`` (config/scene.yaml), and
  ``PARAMS``, the one declaration of each parameter (YAML key, unit, range).
- ``path``: ``Path``, ``load_path``, ``motion_path``, ``ObjectMotion``, ``rot_xyz``, ``A_matrix``, ``A_dot``.
- ``grasp``: ``net_wrench``, ``grasp_matrix``, ``W_pinv``, ``V``, ``V_pinv``, ``contact_wrenches``,
  ``contact_forces``, ``internal_wrench``, ``friction_ratio``, ``static_fp_min``.
- ``friction``: ``FRICTION_MODELS``, ``torsional_mu``, ``cone_ratio``: the one definition of eqs 12 and 15.
- ``kinematics``: ``UR10E_DH``, ``Arm`` (fk, jacobian, ik, ik_nearest), ``track_ik``.
- ``palms``: ``palm_motion`` → ``PalmMotion`` (palm pose, twist, twist derivative).
- ``plan``: ``Plan`` (plan.json), ``rotations``: quaternions and pose distance.

Submodules are imported explicitly (``from dual_grasp.model.grasp import contact_forces``) so that
loading a scene does not pull in pinocchio.
"""
