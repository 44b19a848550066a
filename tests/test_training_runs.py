"""Training runs that lose nothing: interrupt = save, resume from anything saved, never
clobber, no stray MuJoCo log; all through the real train.py entry point."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TRAIN = REPO / "training/train.py"


def _config(tmp: Path, steps: int = 256, checkpoint_freq: int = 100000) -> Path:
    """A tiny config: 4 native envs, 32-step rollouts, evaluations rare."""
    cfg = tmp / "tiny.yaml"
    text = (REPO / "training/configs/default.yaml").read_text()
    text = (text.replace("n_envs: 16", "n_envs: 4").replace("n_steps: 256", "n_steps: 32")
            .replace("batch_size: 1024", "batch_size: 64")
            .replace("total_timesteps: 40000", f"total_timesteps: {steps}")
            .replace("checkpoint_freq: 20000", f"checkpoint_freq: {checkpoint_freq}")
            .replace("freq: 10000", "freq: 1000000"))
    cfg.write_text(text)
    return cfg


def _train(tmp: Path, *extra: str, cfg: Path | None = None, **popen) -> subprocess.Popen:
    cmd = [sys.executable, str(TRAIN), "--config", str(cfg or _config(tmp)), "--run-name",
           "run", "--results-dir", str(tmp / "results"), "--policies-dir",
           str(tmp / "policies"), "--no-progress", *extra]
    return subprocess.Popen(cmd, cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **popen)


def _run(tmp: Path, *extra: str, cfg: Path | None = None) -> subprocess.CompletedProcess:
    p = _train(tmp, *extra, cfg=cfg)
    out, err = p.communicate(timeout=600)
    return subprocess.CompletedProcess(p.args, p.returncode, out, err)


def _digest(d: Path) -> dict:
    return {str(f.relative_to(d)): hashlib.sha256(f.read_bytes()).hexdigest()
            for f in sorted(d.rglob("*")) if f.is_file()}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """One finished tiny run with a checkpoint every 128 steps."""
    tmp = tmp_path_factory.mktemp("runs")
    r = _run(tmp, cfg=_config(tmp, steps=256, checkpoint_freq=128))
    assert r.returncode == 0, r.stderr
    return tmp


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_saves_the_run_and_exits_130(tmp_path, sig):
    """A signal mid-training saves model, statistics, configs and metadata (interrupted),
    draws the learning curve, says how to continue and exits with 130."""
    p = _train(tmp_path, cfg=_config(tmp_path, steps=10_000_000))
    progress = tmp_path / "results/run/progress.csv"
    deadline = time.time() + 300
    while not progress.exists() and time.time() < deadline and p.poll() is None:
        time.sleep(0.5)
    time.sleep(3.0)  # well inside learn()
    p.send_signal(sig)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 130, err
    pol = tmp_path / "policies/run"
    for f in ("model.zip", "vecnormalize.pkl", "env_config.json", "train_config.yaml",
              "metadata.json"):
        assert (pol / f).is_file(), f
    meta = json.loads((pol / "metadata.json").read_text())
    assert meta["interrupted"] is True and 0 < meta["total_timesteps"] < 10_000_000
    assert (tmp_path / "results/run/learning_curve.png").is_file()
    assert "--resume" in err and "Traceback" not in err
    assert not list(pol.glob(".*tmp*"))  # no temporary file left behind


def test_rerun_of_a_taken_name_is_refused_and_touches_nothing(finished):
    """Same run name again: exit 2, both run directories byte for byte unchanged."""
    before = _digest(finished / "policies/run"), _digest(finished / "results/run")
    r = _run(finished)
    assert r.returncode == 2 and "--overwrite" in r.stderr
    assert (_digest(finished / "policies/run"), _digest(finished / "results/run")) == before


def test_resume_from_a_checkpoint_continues_and_appends(finished, tmp_path):
    """--resume checkpoints/ppo_128_steps.zip: the step count goes on from 128, monitor
    and progress logs gain rows, the earlier ones stay."""
    import shutil

    work = tmp_path / "w"
    shutil.copytree(finished, work)
    ck = work / "policies/run/checkpoints/ppo_128_steps.zip"
    assert ck.is_file() and (ck.parent / "ppo_vecnormalize_128_steps.pkl").is_file()
    res = work / "results/run"
    rows_before = len((res / "progress.csv").read_text().splitlines())
    monitors_before = sorted(p.name for p in res.glob("monitor_*.monitor.csv"))
    first = {n: (res / n).read_text() for n in monitors_before}
    r = _run(work, "--resume", str(ck), cfg=_config(work, steps=128))
    assert r.returncode == 0, r.stderr
    meta = json.loads((work / "policies/run/metadata.json").read_text())
    assert meta["total_timesteps"] >= 256 and meta["steps_this_run"] >= 128
    assert meta["resumed_from"] == str(ck) and meta["segments"][0]["total_timesteps"] >= 256
    assert len((res / "progress.csv").read_text().splitlines()) > rows_before
    monitors = sorted(p.name for p in res.glob("monitor_*.monitor.csv"))
    assert len(monitors) == len(monitors_before) + 1
    assert all((res / n).read_text() == first[n] for n in monitors_before)


def test_overwrite_replaces_a_taken_run(finished, tmp_path):
    """--overwrite deletes the old run first: one monitor file, a fresh metadata."""
    import shutil

    work = tmp_path / "w"
    shutil.copytree(finished, work)
    r = _run(work, "--overwrite", cfg=_config(work, steps=128))
    assert r.returncode == 0, r.stderr
    assert not list((work / "policies/run/checkpoints").glob("ppo_256_steps.zip"))
    assert len(list((work / "results/run").glob("monitor_*.monitor.csv"))) == 1


def test_resume_of_a_missing_checkpoint_fails_clearly(tmp_path):
    """A --resume path that is neither a run nor a checkpoint: exit 2 naming it."""
    r = _run(tmp_path, "--resume", str(tmp_path / "nothing.zip"))
    assert r.returncode == 2 and "nothing.zip" in r.stderr
    assert not (tmp_path / "policies").exists()


def test_no_mujoco_log_file_in_the_working_directory(tmp_path):
    """An instability is logged through Python's logging, not into MUJOCO_LOG.TXT."""
    code = ("import logging, numpy as np, gymnasium as gym, rwd_env\n"
            "logging.basicConfig()\n"
            "e = gym.make('RemoteWireDrive-v0'); e.reset(seed=0)\n"
            "e.unwrapped.core.sim.fields['qvel'][0, 0] = np.nan\n"
            "print(e.step(np.zeros(4))[4]['termination'])\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, check=True, env={**os.environ})
    assert r.stdout.strip() == "simulation_error"
    assert "rwd_env.mujoco" in r.stderr and "QVEL" in r.stderr
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_init_from_none_starts_fresh_whatever_the_config_names(tmp_path):
    """--init-from none drops the config's init_from (here a directory that does not
    exist, which the run would refuse): the run trains from fresh weights and the saved
    config says so; a named directory overrides the config's the same way."""
    cfg = _config(tmp_path)
    cfg.write_text(cfg.read_text() + "init_from: policies/no_such_run\n")
    bad = _run(tmp_path, cfg=cfg)
    assert bad.returncode != 0 and "no_such_run" in bad.stderr
    ok = _run(tmp_path, "--init-from", "none", "--overwrite", cfg=cfg)
    assert ok.returncode == 0, ok.stderr
    saved = (tmp_path / "policies" / "run" / "train_config.yaml").read_text()
    assert "init_from" not in saved


def test_metadata_names_the_cpu_and_the_libraries_that_fix_the_bits(finished):
    """Two hosts with one platform string trained one seed to different policies, so the
    metadata says which CPU and which torch and numpy trained it."""
    import numpy as np
    import torch

    meta = json.loads((finished / "policies/run/metadata.json").read_text())
    assert meta["torch"] == torch.__version__ and meta["numpy"] == np.__version__
    assert "cpu" in meta and (meta["cpu"] is None or meta["cpu"].strip() == meta["cpu"] != "")

