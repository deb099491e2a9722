"""Math core: grasp model (eqs 1-16), B-spline path and XYZ Euler kinematics (17-22), UR10e kinematics.

Pure numpy/scipy + pinocchio, no ROS. Modules:

- ``scene``: ``load_scene``, ``scene_from_dict``, ``Scene``, ``RobotSetup`` (config/scene.yaml).
- ``path``: ``Path``, ``load_path``, ``motion_path``, ``ObjectMotion``, ``rot_xyz``, ``A_matrix``, ``A_dot``.
- ``grasp``: ``net_wrench``, ``grasp_matrix``, ``W_pinv``, ``V``, ``V_pinv``, ``contact_wrenches``,
  ``contact_forces``, ``internal_wrench``, ``FRICTION_MODELS``, ``friction_ratio``, ``static_fp_min``.
- ``kinematics``: ``UR10E_DH``, ``Arm`` (fk, jacobian, ik, ik_nearest), ``track_ik``.
- ``palms``: ``palm_motion`` → ``PalmMotion`` (palm pose, twist, twist derivative).

Submodules are imported explicitly (``from dual_grasp.model.grasp import contact_forces``) so that
loading a scene does not pull in pinocchio.
"""
