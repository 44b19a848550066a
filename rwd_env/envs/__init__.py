"""Gymnasium environments of the remotely wire-driven quadruped."""

from rwd_env.envs.core import in_mirrored_half, mirror_action, mirror_observation
from rwd_env.envs.wire_drive_env import (
    EnvConfig,
    ObservationHistory,
    RemoteWireDriveEnv,
    RewardWeights,
    assemble_observation,
    motor_pieces,
    observation_bounds,
    observation_layout,
)

__all__ = ["EnvConfig", "ObservationHistory", "RemoteWireDriveEnv", "RewardWeights",
           "assemble_observation", "in_mirrored_half", "mirror_action",
           "mirror_observation", "motor_pieces", "observation_bounds", "observation_layout"]
