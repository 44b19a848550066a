"""rwd-env: simulation and learning stack for a remotely wire-driven walking robot.

Importing the package registers the Gymnasium environments:

* ``RemoteWireDrive-v0``: floor walking, 30 s episodes (1500 steps at 50 Hz);
* ``RemoteWireDriveMidair-v0``: the suspended robot tracking the planned foot paths,
  20 s episodes (1000 steps).

Both have a native vector env: ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point", **env_kwargs)`` steps N robots in one batched
physics call (``rwd_env.envs.vector_env``).
"""

import logging

import gymnasium
import mujoco

__version__ = "0.1.0"

LOG = logging.getLogger("rwd_env.mujoco")


def _mujoco_warning(message: str) -> None:
    """MuJoCo's warnings (instabilities, buffer overflows) go to Python's logging."""
    LOG.warning("MuJoCo: %s", message)


# without a handler MuJoCo appends every warning to a MUJOCO_LOG.TXT in the working
# directory; a handler of the user's, set before this import, is left in place
if mujoco.get_mju_user_warning() is None:
    mujoco.set_mju_user_warning(_mujoco_warning)

from rwd_env.params import CONTROL_DT  # noqa: E402  (after MuJoCo's warning handler)

CONTROL_HZ = round(1 / CONTROL_DT)  # control periods per second of episode time limits
FLOOR_ENV_ID = "RemoteWireDrive-v0"
MIDAIR_ENV_ID = "RemoteWireDriveMidair-v0"

for _id, _task, _seconds in ((FLOOR_ENV_ID, "floor", 30), (MIDAIR_ENV_ID, "midair", 20)):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point="rwd_env.envs.wire_drive_env:RemoteWireDriveEnv",
            vector_entry_point="rwd_env.envs.vector_env:RemoteWireDriveVectorEnv",
            max_episode_steps=_seconds * CONTROL_HZ,
            kwargs={"task": _task},
        )
