"""The gait task's environment: `GaitEnv` (``legged_env.py``) built from the MDP terms of ``mdp/`` and the terrain of
``terrain/``; its config (``config.py``), observation layout (``spec.py``), typed data contract (``data.py``), per-world
settings (``worlds.py``) and left-right mirror (``mirror.py``). The task registry lives one layer up, in
`legged_gait.tasks`."""
