"""Go1 leg kinematics (FK/IK), trajectory optimization of periodic gaits, and the CAMP motion dataset format.

``kinematics`` and ``dataset`` need only numpy; ``trajopt`` imports casadi (optional extra "motion") when a
problem is solved.
"""
