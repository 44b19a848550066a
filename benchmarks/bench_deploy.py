"""Control-cycle time of the hardware runner over the emulated bus, and inference alone.

    python benchmarks/bench_deploy.py [--policy policies/floor] [--seconds 10]

One cycle = SYNC_READ of 8 motors (current, velocity, position) + Hardware Error Status
poll of one motor + observation + ONNX inference + SYNC_WRITE of 8 goals, through the
unmodified dynamixel-sdk and a pseudo-terminal to emulated XM430s (whose replies are
instant, so this measures host-side cost). The bytes on a real 1 Mbps bus are counted
from the packet sizes and added as wire time. Writes results/benchmarks/deploy.{md,json}.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np
from _report import write_report

from rwd_env.deploy.config import MotorConfig
from rwd_env.deploy.runner import PolicyController
from rwd_env.deploy.simrun import run_over_emulated_bus

BAUD = 1_000_000
BITS_PER_BYTE = 10  # 8N1


def bus_bytes_per_cycle(n_motors: int = 8) -> int:
    """Bytes on the wire for one cycle, from the Protocol 2.0 packet layouts."""
    sync_read = 14 + n_motors  # header(4) id len(2) inst addr(2) len(2) crc(2) + ids
    status = 11 + 10  # header(4) id len(2) inst err crc(2) + 10 data bytes, per motor
    poll = 14 + 12  # READ of 1 byte and its status
    sync_write = 14 + n_motors * 5  # + (id + 4 bytes) per motor
    return sync_read + n_motors * status + poll + sync_write


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--policy", type=Path, default=Path("policies/floor"))
    ap.add_argument("--seconds", type=float, default=10.0, help="gait seconds to run")
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    a = ap.parse_args()
    cfg = MotorConfig(ramp_time=0.0)
    pol = a.policy if (a.policy / "policy.onnx").is_file() else None
    s = run_over_emulated_bus(pol, a.seconds, cfg)
    cycles = np.array(s["runner"].cycle_times) * 1e3
    infer_ms = float("nan")
    if pol:
        pc = PolicyController(pol, cfg)
        obs = np.zeros(pc.meta["obs_dim"], np.float32)
        for _ in range(100):
            pc(obs)
        t0 = time.perf_counter()
        for _ in range(2000):
            pc(obs)
        infer_ms = (time.perf_counter() - t0) / 2000 * 1e3
    wire_ms = bus_bytes_per_cycle() * BITS_PER_BYTE / BAUD * 1e3
    # includes the lock-step MuJoCo step inside the emulator's SYNC_WRITE handling
    info = {"command": "python benchmarks/bench_deploy.py", "machine": platform.platform(),
            "cpu_count": os.cpu_count(), "policy": str(pol) if pol else "open loop",
            "cycle_ms_median": float(np.median(cycles)),
            "cycle_ms_p99": float(np.percentile(cycles, 99)),
            "inference_ms": infer_ms, "bus_bytes_per_cycle": bus_bytes_per_cycle(),
            "bus_wire_time_ms_at_1Mbps": wire_ms,
            "note": "cycle time over the emulated bus includes the simulator step the "
                    "emulator runs on each SYNC_WRITE; on hardware add the wire time and "
                    "the USB latency (set the FTDI latency timer to 1 ms)"}
    est = info["cycle_ms_median"] + wire_ms + 2.0  # + ~1 ms USB latency per read transaction
    info["estimated_hardware_cycle_ms"] = est
    info["achievable_control_rate_hz"] = 1000.0 / est
    table = "\n".join([
        f"Regenerate: `{info['command']}` on {info['machine']}, {info['cpu_count']} cores; "
        f"policy: {info['policy']}.", "",
        "| measurement | ms |", "|---|---:|",
        f"| control cycle over the emulated bus, median | {info['cycle_ms_median']:.2f} |",
        f"| control cycle over the emulated bus, 99th percentile | {info['cycle_ms_p99']:.2f} |",
        f"| ONNX inference alone | {infer_ms:.3f} |",
        f"| bus wire time at 1 Mbps ({info['bus_bytes_per_cycle']} bytes) | {wire_ms:.2f} |",
        f"| estimated hardware cycle (+2 ms USB latency) | {est:.2f} |", "",
        f"Achievable control rate: about {info['achievable_control_rate_hz']:.0f} Hz "
        "(the env runs at 50 Hz)."])
    write_report(a.out, "deploy", table, info)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
