"""MkDocs hooks: every table a page shows of the code is generated from the code at build time.

A page asks for a table with a line of its own, ``<!-- gen: NAME key=value ... -->``; the
hook replaces it with the generated Markdown before the page is rendered (so the API
reference's ``::: module`` lines it writes are then expanded by mkdocstrings). The
generators are plain functions of this module (``GENERATORS``), so the tests call the same
ones (``tests/test_docs.py``). Images under ``results/`` are added to the site at
``results/...`` so that pages show the committed figures where they lie.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import os
import pkgutil
import re
import shlex
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
GEN = re.compile(r"^<!-- gen: (\w+)((?: [\w-]+=\S+)*) -->$", re.M)
os.environ.setdefault("MUJOCO_GL", "egl")


# ---- reading comments beside the code ------------------------------------------------
def _comments(source: str) -> tuple[dict[str, str], dict[str, str]]:
    """(``name -> trailing comment``, ``name -> comment block above``) of the assignments
    ``name[: type] = value`` in ``source``. A trailing comment on a line filled to the
    wrap (85 characters or more), its sentence unfinished, goes on in the comment lines
    below it at the same indent; any other comment block belongs to the assignment under
    it."""
    lines = source.splitlines()
    pat = re.compile(r"^\s*(\w+)\s*(?::[^=]+)?=\s*.+?\s+#\s?(.*)$")
    after: dict[str, str] = {}
    used: set[int] = set()
    for i, line in enumerate(lines):
        m = pat.match(line)
        if not m:
            continue
        text = [m.group(2).strip()]
        indent = len(line) - len(line.lstrip())
        j = i + 1
        open_end = not text[0].endswith((".", ")", "]"))  # the sentence goes on below
        while (open_end and len(lines[j - 1]) >= 85 and j < len(lines)
               and lines[j].strip().startswith("#")
               and len(lines[j]) - len(lines[j].lstrip()) == indent):
            text.append(lines[j].strip().lstrip("# ").strip())
            used.add(j)
            j += 1
        after[m.group(1)] = " ".join(text)
    above: dict[str, str] = {}
    block: list[str] = []
    for i, line in enumerate(lines):
        s = line.strip()
        if s.startswith("#") and i not in used:
            text = s.lstrip("# ").strip()
            if not text.startswith("---"):  # a section rule, not this value's comment
                block.append(text)
            continue
        m = re.match(r"^\s*(\w+)\s*(?::[^=]+)?=", line)
        if m and block:
            above[m.group(1)] = " ".join(block)
        block = []
    return after, above


def _cell(x) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _table(head: list[str], rows: list[list]) -> str:
    return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                     + ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows])


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return repr(v) if isinstance(v, str) else str(v)


# ---- generators ---------------------------------------------------------------------
def constants() -> str:
    """Every module-level constant of ``rwd_env.params``: value, unit and source."""
    import rwd_env.params as params

    src = inspect.getsource(params)
    after, above = _comments(src)
    rows = []
    for node in ast.parse(src).body:
        if isinstance(node, ast.Assign | ast.AnnAssign):
            target = node.targets[0] if isinstance(node, ast.Assign) else node.target
            if isinstance(target, ast.Name) and target.id.isupper():
                v = getattr(params, target.id)
                if isinstance(v, int | float | str | tuple):
                    note = " ".join(x for x in (above.get(target.id), after.get(target.id))
                                    if x)
                    rows.append([f"`{target.id}`", _fmt(v), note])
    return _table(["constant", "value", "unit, source, reasoning"], rows)


def _dataclass_table(cls, instance=None, extra=None) -> str:
    """Fields of a dataclass with their defaults and the comments beside them."""
    import dataclasses

    src = inspect.getsource(cls)
    after, above = _comments(src)
    inst = instance if instance is not None else cls()
    rows = []
    for f in dataclasses.fields(cls):
        v = getattr(inst, f.name)
        shown = type(v).__name__ + "()" if dataclasses.is_dataclass(v) else _fmt(v)
        note = " ".join(x for x in (above.get(f.name), after.get(f.name)) if x)
        rows.append([f"`{f.name}`", shown, *(extra(f.name) if extra else []), note])
    return rows


def physics_params() -> str:
    """``PhysicsParams``: every simulated physical parameter, its default and source."""
    from rwd_env.params import PhysicsParams

    return _table(["field", "default", "unit, source"], _dataclass_table(PhysicsParams))


def robot_design() -> str:
    """``RobotDesign``: every field of a design, the paper's value, the accepted bounds, the
    searched range and the source."""
    from rwd_env.design import BOUNDS, LINK_COUNT_BOUNDS, RobotDesign
    from rwd_env.experiments.design_search import CATEGORICAL, SEARCH_SPACE

    def extra(name):
        b = BOUNDS.get(name)
        r = SEARCH_SPACE.get(name) or CATEGORICAL.get(name)
        if name == "tether_link_count":
            lo, hi = LINK_COUNT_BOUNDS
            return [f"{lo} to {hi} links", "fixed"]
        return [f"[{b[0]:g}, {b[1]:g}]" if b else "",
                (f"[{r[0]:g}, {r[1]:g}]" if name in SEARCH_SPACE else
                 " / ".join(str(x).lower() for x in r)) if r else "fixed"]

    return _table(["field", "paper", "accepted", "searched", "unit, source"],
                  _dataclass_table(RobotDesign, extra=extra))


def env_args(task: str = "floor") -> str:
    """``EnvConfig`` fields (the env's keyword arguments): default for ``task``, whether a
    policy brings it (the contract, ``POLICY_KEYS``) or the evaluation sets it."""
    from rwd_env.envs.config import POLICY_KEYS, EnvConfig

    def kind(name):
        return ["policy" if name in POLICY_KEYS else "evaluation"]

    return _table(["argument", "default", "set by", "meaning"],
                  _dataclass_table(EnvConfig, EnvConfig(task=task), kind))


def rewards(task: str = "floor") -> str:
    """The reward's terms for ``task`` in the order they are summed, each weight's
    default and formula."""
    from rwd_env.envs.config import FLOOR_TERMS, MIDAIR_TERMS, RewardWeights

    after, _ = _comments(inspect.getsource(RewardWeights))
    w = RewardWeights()
    terms = FLOOR_TERMS if task == "floor" else MIDAIR_TERMS
    return _table(["term (`info[\"reward_<term>\"]`)", "weight", "weight x"],
                  [[f"`{t}`", _fmt(getattr(w, t)), after.get(t, "")] for t in terms])


def _config(task: str, opts: dict):
    from rwd_env.envs.config import EnvConfig

    kw = {k: (int(v) if v.isdigit() else v in ("1", "true", "True")) for k, v in opts.items()}
    return EnvConfig(task=task, **kw)


def observation(task: str = "floor", **opts) -> str:
    """The observation layout of ``task`` with ``opts`` (EnvConfig fields: history_steps=4,
    privileged=1, ...), from ``rwd_env.envs.observation_layout``."""
    from rwd_env.envs import observation_layout

    lay = observation_layout(_config(task, opts))
    return _table(["piece", "slice", "size", "unit", "bounds", "on the robot"],
                  [[f"`{p['name']}`", f"{p['start']}:{p['stop']}", p["stop"] - p["start"],
                    p["unit"], f"[{p['low']:g}, {p['high']:g}]",
                    "yes" if p["deployable"] else "simulation only"] for p in lay])


def actions(task: str = "floor", **opts) -> str:
    """Each action entry of ``task`` with ``opts``, its unit and scale."""
    from rwd_env import names
    from rwd_env.envs.config import N_RESIDUALS, action_dim

    cfg = _config(task, opts)
    rows = [[i, f"`{w}`", f"x {cfg.residual_scale * 1000:g} mm of wire, added to the open "
             f"loop's command", "[-1, 1]"] for i, w in enumerate(names.WIRES[:N_RESIDUALS])]
    if action_dim(cfg) > N_RESIDUALS:
        rows += [[4, "`walking_scale`", f"walking scale x (1 + {cfg.modulation_scale:g} a)",
                  "[-1, 1]"],
                 [5, "`turn`", f"turn + {cfg.modulation_scale:g} a, clipped to [-1, 1]",
                  "[-1, 1]"]]
    return _table(["index", "name", "meaning", "range"], rows)


# what each info key says; info_keys() refuses a key the env has and this does not
INFO_DOC = {
    "x_position": "torso x, world frame, m", "y_position": "torso y, world frame, m",
    "foot_error": "RMS over the 4 feet of their distance from the plan (torso frame), m",
    "leg_foot_error": "(4,) each foot's distance from its planned position, m",
    "feet": "(4, 2) each foot's (x, z) from its shoulder axis, torso frame, m",
    "planned_feet": "(4, 2) the plan's feet (no turn), m",
    "wire_tension": "(4,) drive-wire tensions at the legs, N",
    "gait_time": "the gait clock, s", "progress": "along the start heading, m",
    "lateral": "offset from the start heading's line, m (left +)",
    "heading_error": "yaw minus the start heading, rad", "roll": "torso roll, rad",
    "pitch": "torso pitch, rad", "yaw": "torso yaw, rad",
    "swing_feet_on_floor": "swing feet (by plan) touching the floor: the drag",
    "swing_feet_planned": "feet the plan has in swing",
    "foot_contacts": "(4,) bool, each foot touching the floor (`names.FEET` order)",
    "tether_angles": "(7,) the chain's joint angles, rad",
    "tether_slack": "how much farther the torso can get from the chain's first joint, m",
    "tether_taut": "the chain is straight (slack below `tether_taut_slack`): the walk's end",
    "clamped": "(4,) bool, the wire envelope cut the command",
    "command": "(2,) the walking command this step walked to: forward m/s, yaw rate rad/s "
               "(with `commands`)",
    "action_clipped": "an action entry was outside [-1, 1]",
    "wire_command": "(4,) the wire command sent, m", "open_loop_command": "(4,) the plan's, m",
    "walking_scale": "the gait clock's rate this period", "turn": "the turn command",
    "termination": "None, or why the episode terminated (flipped, torso_on_floor, "
                   "wire_limit, tension_limit, simulation_error)",
    "sim_error": "the physics failed (the robot must be reset)",
}


def info_keys(task: str = "floor") -> str:
    """The keys of ``info`` after a step of ``task``'s env, read from a real step."""
    import gymnasium as gym
    import numpy as np

    import rwd_env  # noqa: F401

    env_id = "RemoteWireDrive-v0" if task == "floor" else "RemoteWireDriveMidair-v0"
    env = gym.make(env_id)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    env.close()
    rows = []
    for k in sorted(info):
        if k.startswith("reward_"):
            continue
        if k not in INFO_DOC:
            raise KeyError(f"info key {k!r} has no description in docs/hooks.py INFO_DOC")
        v = info[k]
        shape = getattr(v, "shape", ())
        rows.append([f"`{k}`", type(v).__name__ if not shape else f"array {shape}",
                     INFO_DOC[k]])
    rows.append(["`reward_<term>`", "float", "each weighted reward term; they sum to the "
                 "reward exactly"])
    return _table(["key", "type", "meaning"], rows)


def registered() -> str:
    """The registered env ids: task, episode length, entry points."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    rows = []
    for k in sorted(i for i in gym.registry if i.startswith("RemoteWire")):
        s = gym.spec(k)
        rows.append([f"`{k}`", s.kwargs["task"], f"{s.max_episode_steps} steps "
                     f"({s.max_episode_steps * 0.02:g} s)", f"`{s.entry_point}`",
                     f"`{s.vector_entry_point}`"])
    return _table(["id", "task", "time limit", "entry point", "vector entry point"], rows)


def cli(cmd: str) -> str:
    """``cmd --help`` (``cmd`` with ``+`` for spaces, e.g. ``training/train.py`` or
    ``-m+rwd_env.deploy+run``), run with this Python from the repository root."""
    args = shlex.split(cmd.replace("+", " "))
    p = subprocess.run([sys.executable, *args, "--help"], cwd=REPO, capture_output=True,
                       text=True, timeout=300, env={**os.environ, "COLUMNS": "100"})
    if p.returncode != 0:
        raise RuntimeError(f"{cmd} --help exited {p.returncode}: {p.stderr[-2000:]}")
    shown = "python " + " ".join(args)
    return f"```text\n$ {shown} --help\n{p.stdout.rstrip()}\n```"


def experiments_cli() -> str:
    """``--help`` of every experiment module (``python -m rwd_env.experiments.<name>``),
    read in this process from each module's ``main``."""
    import contextlib
    import io

    import rwd_env.experiments as ex

    parts = []
    for m in sorted(pkgutil.iter_modules(ex.__path__), key=lambda m: m.name):
        mod = importlib.import_module(f"rwd_env.experiments.{m.name}")
        if not hasattr(mod, "main"):
            continue
        buf = io.StringIO()
        old = os.environ.get("COLUMNS")
        os.environ["COLUMNS"] = "100"
        try:
            with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
                mod.main(["--help"])
        finally:
            if old is None:
                os.environ.pop("COLUMNS")
            else:
                os.environ["COLUMNS"] = old
        parts.append(f"### `python -m rwd_env.experiments.{m.name}`\n\n```text\n"
                     f"{buf.getvalue().rstrip()}\n```")
    return "\n\n".join(parts)


def motor_config() -> str:
    """The runner's motor configuration and safety limits (``MotorConfig``, the JSON file
    ``--motors`` reads), defaults and reasons."""
    from rwd_env.deploy.config import MotorConfig

    return _table(["field", "default", "meaning"], _dataclass_table(MotorConfig))


def configs() -> str:
    """Every training config in ``training/configs`` with its header comment."""
    parts = []
    for f in sorted((REPO / "training/configs").glob("*.yaml")):
        head = []
        for line in f.read_text().splitlines():
            if not line.startswith("#"):
                break
            head.append(line.lstrip("# ").rstrip())
        parts.append(f"### `training/configs/{f.name}`\n\n" + (" ".join(head) or
                                                              "(no header comment)"))
    return "\n\n".join(parts)


def results() -> str:
    """Every committed table under ``results/`` (the Markdown files), each under its path:
    each says the command that regenerates it, the machine and the seeds."""
    parts = []
    for f in sorted((REPO / "results").rglob("*.md")):
        rel = f.relative_to(REPO)
        parts.append(f"### `{rel}`\n\n{results_file(str(rel))}")
    return "\n\n".join(parts)


def results_file(path: str) -> str:
    """One committed results table, inlined (its headings below the page's)."""
    f = REPO / path
    if not f.is_file():
        return f"(`{path}` is not committed yet: run the command above to make it)"
    body = f.read_text().strip()
    return re.sub(r"^(#+) ", lambda m: "#" * min(len(m.group(1)) + 2, 6) + " ", body,
                  flags=re.M)


def public_modules() -> list[str]:
    """Every public module of ``rwd_env`` (no part of its name starts with ``_``)."""
    import rwd_env

    mods = ["rwd_env"]
    for m in pkgutil.walk_packages(rwd_env.__path__, "rwd_env."):
        if not any(p.startswith("_") for p in m.name.split(".")[1:]):
            mods.append(m.name)
    return sorted(mods)


def _summary(doc: str | None) -> str:
    """The first paragraph of a docstring, on one line."""
    para = []
    for line in (doc or "").strip().splitlines():
        if not line.strip():
            break
        para.append(line.strip())
    return " ".join(para)


def modules() -> str:
    """Every public module of ``rwd_env`` and every script of ``training/`` and
    ``benchmarks/``, with the first paragraph of its docstring: the layout as it is."""
    rows = [[f"`{m}`", _summary(importlib.import_module(m).__doc__)]
            for m in public_modules()]
    for folder in ("training", "benchmarks"):
        for f in sorted((REPO / folder).glob("*.py")):
            doc = ast.get_docstring(ast.parse(f.read_text()))
            rows.append([f"`{folder}/{f.name}`", _summary(doc)])
    return _table(["module or script", "what it is"], rows)


def api() -> str:
    """The API reference: every public module, from its docstrings (mkdocstrings)."""
    parts = []
    for m in public_modules():
        importlib.import_module(m)
        parts.append(f"## `{m}`\n\n::: {m}\n    options:\n      show_root_heading: false\n"
                     f"      members_order: source\n      show_source: false\n")
    return "\n".join(parts)


GENERATORS = {"constants": constants, "physics_params": physics_params,
              "env_args": env_args, "rewards": rewards, "observation": observation,
              "actions": actions, "info_keys": info_keys, "registered": registered,
              "cli": cli, "experiments_cli": experiments_cli, "motor_config": motor_config,
              "configs": configs, "results": results, "results_file": results_file,
              "modules": modules, "api": api, "robot_design": robot_design}


def expand(markdown: str) -> str:
    """``markdown`` with every ``<!-- gen: ... -->`` line replaced by its table."""
    def one(m: re.Match) -> str:
        name = m.group(1)
        if name not in GENERATORS:
            raise KeyError(f"unknown generated table {name!r}; known: {sorted(GENERATORS)}")
        kw = dict(a.split("=", 1) for a in m.group(2).split())
        return GENERATORS[name](**kw)

    return GEN.sub(one, markdown)


# ---- MkDocs hooks ---------------------------------------------------------------------
def on_page_markdown(markdown, page, config, files):
    return expand(markdown)


def on_files(files, config):
    """The committed figures under ``results/`` join the site at ``results/...``."""
    from mkdocs.structure.files import File

    for f in sorted((REPO / "results").rglob("*")):
        if f.suffix.lower() in (".png", ".gif", ".mp4", ".svg"):
            rel = f.relative_to(REPO).as_posix()
            files.append(File.generated(config, rel, abs_src_path=str(f)))
    return files
