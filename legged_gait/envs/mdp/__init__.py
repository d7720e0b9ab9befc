"""MDP terms of the gait task, pure batched torch: gait clock, rewards, commands, terrain curriculum."""

from legged_gait.envs.mdp.commands import (
    AGILE_CID,
    CURRICULUM_NAMES,
    FIXED_CID,
    STANDING_CID,
    CommandCfg,
    CommandSampler,
    curriculum_ids,
)
from legged_gait.envs.mdp.curriculum import TERRAIN_TYPES, TerrainCurriculum, TerrainCurriculumCfg
from legged_gait.envs.mdp.gait import GaitCfg, GaitClock, advance_phase, contact_schedule
from legged_gait.envs.mdp.rewards import RewardCfg, RewardManager, RewardTermCfg, RewardTerms, reward_term

__all__ = [
    "AGILE_CID",
    "CURRICULUM_NAMES",
    "FIXED_CID",
    "STANDING_CID",
    "TERRAIN_TYPES",
    "CommandCfg",
    "CommandSampler",
    "GaitCfg",
    "GaitClock",
    "RewardCfg",
    "RewardManager",
    "RewardTermCfg",
    "RewardTerms",
    "TerrainCurriculum",
    "TerrainCurriculumCfg",
    "advance_phase",
    "contact_schedule",
    "curriculum_ids",
    "reward_term",
]
