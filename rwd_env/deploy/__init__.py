"""Hardware runner for the 8 Dynamixel XM430-W210 motors, and an emulated bus to test it.

``python -m rwd_env.deploy {scan,calibrate,run,sim}``; see ``rwd_env.deploy.cli``.
"""
