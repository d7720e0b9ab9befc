"""The CAMP state layout has one home (issue 33, item 3): `motion.dataset.CAMP_STATE_LAYOUT`, which the env's
``camp_state`` observation group and the dataset's ``states`` columns both follow."""

from __future__ import annotations

from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, ObsGroup, group_dim
from legged_gait.envs.spec import OBSERVATION_DIMS
from legged_gait.motion.dataset import CAMP_STATE_LAYOUT, CAMP_STATE_SLICES, JOINT_VEL, STATE_DIM


def test_the_observation_group_is_built_from_the_dataset_layout():
    group = OBSERVATION_GROUPS["camp_state"]
    assert isinstance(group, ObsGroup)
    assert [(name, t.dim) for name, t in group.terms.items()] == list(CAMP_STATE_LAYOUT)
    assert group_dim("camp_state") == STATE_DIM == OBSERVATION_DIMS["camp_state"]
    cols = group.columns()
    start = 0
    for name, width in CAMP_STATE_LAYOUT:  # the dataset's slices are the group's columns of the same quantity
        assert CAMP_STATE_SLICES[name] == slice(start, start + width)
        term = group.terms[name]
        assert cols[CAMP_STATE_SLICES[name]] == list(term.columns)
        start += width
    assert cols[JOINT_VEL][0] == "FL_hip_joint_vel"
