"""rwd-env: simulation and learning stack for a remotely wire-driven walking robot.

Importing the package registers the Gymnasium environments:

* ``RemoteWireDrive-v0``: floor walking, 30 s episodes (1500 steps at 50 Hz);
* ``RemoteWireDriveMidair-v0``: the suspended robot tracking the planned foot paths,
  20 s episodes (1000 steps).
"""

import gymnasium

__version__ = "0.1.0"

CONTROL_HZ = 50
FLOOR_ENV_ID = "RemoteWireDrive-v0"
MIDAIR_ENV_ID = "RemoteWireDriveMidair-v0"

if FLOOR_ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=FLOOR_ENV_ID,
        entry_point="rwd_env.envs.wire_drive_env:RemoteWireDriveEnv",
        max_episode_steps=30 * CONTROL_HZ,
        kwargs={"task": "floor"},
    )
if MIDAIR_ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=MIDAIR_ENV_ID,
        entry_point="rwd_env.envs.wire_drive_env:RemoteWireDriveEnv",
        max_episode_steps=20 * CONTROL_HZ,
        kwargs={"task": "midair"},
    )
