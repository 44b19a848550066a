"""Report scripts beside the library: each regenerates a part of ``results/``.

Run as ``python -m rwd_env.experiments.<name>``; each writes its figures and tables with
the command, machine, seeds and configuration that made them:

* ``calibration``: the open-loop floor walk over many physics, the sensitivity sweep;
* ``reproduce``: the paper's midair and floor experiments in the model;
* ``gait_figures``: the gait pipeline's figures and numbers;
* ``decoupled``: the decoupled-joint check (wire length against the chain's bend);
* ``backend_check``: MuJoCo Warp against MuJoCo C on the open-loop walk;
* ``sysid_truth``: the identification against a known simulated truth.

Nothing in ``rwd_env`` outside this package imports it.
"""
