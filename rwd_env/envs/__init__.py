"""Gymnasium environments of the remotely wire-driven quadruped, and their contract.

* ``config``: ``EnvConfig``, ``RewardWeights``, the reward term lists;
* ``observation``: the observation layout, its batched builder, the left/right mirror;
* ``action``: the batched residual -> wire command mapping;
* ``core``: the env logic over N robots (physics, reward, info), built on the three above;
* ``wire_drive_env`` and ``vector_env``: the Gymnasium single and vector envs over the core.

The hardware runner (``rwd_env.deploy.runner``) uses ``observation`` and ``action`` with
N = 1, so the robot sees and is commanded exactly as the env.
"""

from rwd_env.envs.action import WireCommand, command
from rwd_env.envs.config import EnvConfig, RewardWeights, action_dim
from rwd_env.envs.observation import (
    ObservationBuilder,
    in_mirrored_half,
    mirror_action,
    mirror_observation,
    observation_bounds,
    observation_layout,
)
from rwd_env.envs.wire_drive_env import RemoteWireDriveEnv

__all__ = ["EnvConfig", "ObservationBuilder", "RemoteWireDriveEnv", "RewardWeights",
           "WireCommand", "action_dim", "command", "in_mirrored_half", "mirror_action",
           "mirror_observation", "observation_bounds", "observation_layout"]
