"""Learning framework: GaitActor/GaitCritic (models), CAMP (camp), CAMPPPO (camp_ppo), GaitRunner (runner),
TrainCfg (config) and the policy export (export).

Class names for the rsl-rl train config: ``legged_gait.algo.camp_ppo:CAMPPPO``,
``legged_gait.algo.models:GaitActor``, ``legged_gait.algo.models:GaitCritic``.
"""
