"""The application layer: runs that combine planner, controllers, simulator, nodes and analysis.

Above ``nodes/`` and ``sim/``, below ``cli.py``: the ROS-free closed loop (``closed_loop``), the
``dual-grasp simulate`` run (``simulate``) and the ``dual-grasp demo`` orchestration (``demo``, with its
process supervision in ``processes``, its progress bar in ``progress`` and its summary in ``summary``).
"""
