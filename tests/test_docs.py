"""The README and the docs site: short README, generated tables, and every example runs.

Every ``python`` and ``bash`` block of ``README.md`` and ``docs/**/*.md`` runs here, from the
repository root, unless the line right above its fence says why not
(``<!-- doc-test: skip (reason) -->``); ``<!-- doc-test: replace 'A' => 'B'; ... -->`` runs
it with tiny settings instead. Shell blocks see ``$TMP``, an empty folder holding
``tiny.yaml`` (a training config of a few hundred steps); the Python blocks of one page
run in order in one namespace, as a reader would type them.
"""

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
FENCE = re.compile(r"^```(\w+)\s*$")
DIRECTIVE = re.compile(r"^<!-- doc-test: (skip|replace) ?(.*?) ?-->$")


def _hooks():
    spec = importlib.util.spec_from_file_location("doc_hooks", REPO / "docs/hooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def blocks(path: Path) -> list[dict]:
    """The fenced code blocks of a page: language, code, the doc-test directive above."""
    out, lines, i = [], path.read_text().splitlines(), 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m:
            j = i + 1
            while not lines[j].startswith("```"):
                j += 1
            d = DIRECTIVE.match(lines[i - 1]) if i else None
            out.append({"lang": m.group(1), "code": "\n".join(lines[i + 1:j]),
                        "line": i + 1, "directive": (d.group(1), d.group(2)) if d else None})
            i = j
        i += 1
    return out


def _replaced(code: str, spec: str) -> str:
    for pair in spec.split("; "):
        a, b = re.fullmatch(r"'(.*)' => '(.*)'", pair.strip()).groups()
        if a not in code:
            raise AssertionError(f"doc-test replace: {a!r} is not in the block")
        code = code.replace(a, b)
    return code


def _runnable():
    for page in PAGES:
        for k, b in enumerate(blocks(page)):
            if b["lang"] in ("python", "bash"):
                yield pytest.param(page, k, id=f"{page.relative_to(REPO)}:{b['line']}")


@pytest.fixture(scope="module")
def namespaces():
    return {}


@pytest.mark.parametrize(("page", "k"), list(_runnable()))
def test_every_example_runs(page, k, tmp_path, namespaces):
    """The block runs (with its tiny settings, where it says so) without an error."""
    b = blocks(page)[k]
    code = b["code"]
    if b["directive"] and b["directive"][0] == "skip":
        assert b["directive"][1].startswith("("), "a skipped block says why"
        pytest.skip(f"{page.name}:{b['line']} {b['directive'][1]}")
    if b["directive"]:
        code = _replaced(code, b["directive"][1])
    if b["lang"] == "python":
        ns = namespaces.setdefault(page, {"__name__": "__doc_example__"})
        cwd = os.getcwd()
        try:
            os.chdir(REPO)
            exec(compile(code, f"{page.name}:{b['line']}", "exec"), ns)
        finally:
            os.chdir(cwd)
        return
    tiny = (REPO / "training/configs/default.yaml").read_text()
    for a, c in (("n_envs: 16", "n_envs: 4"), ("n_steps: 256", "n_steps: 32"),
                 ("batch_size: 1024", "batch_size: 64"), ("freq: 10000", "freq: 1000000")):
        tiny = tiny.replace(a, c)
    (tmp_path / "tiny.yaml").write_text(tiny)
    env = {**os.environ, "TMP": str(tmp_path), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    p = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, f"{page.name}:{b['line']} exited {p.returncode}\n{p.stderr[-3000:]}"


def test_the_readme_is_short_and_starts_with_the_two_commands():
    """At most 120 lines; its first code blocks install-and-run and test."""
    text = (REPO / "README.md").read_text()
    assert len(text.splitlines()) <= 120
    first, second = blocks(REPO / "README.md")[:2]
    assert first["code"].startswith("pip install torch==2.13.0 && pip install -e")
    assert "training/train.py" in first["code"]
    assert second["code"] == "python -m pytest tests"


def test_ci_runs_the_readme_s_test_command_and_builds_the_site():
    ci = (REPO / ".ci/run").read_text()
    assert blocks(REPO / "README.md")[1]["code"] in ci.splitlines()
    assert "mkdocs build --strict" in ci


def test_every_page_is_in_the_navigation():
    """mkdocs.yml's nav names every page under docs/ (a page outside it is not found)."""
    nav = (REPO / "mkdocs.yml").read_text()
    for page in (REPO / "docs").rglob("*.md"):
        assert page.relative_to(REPO / "docs").as_posix() in nav, page


def test_the_api_reference_covers_every_public_module():
    hooks = _hooks()
    text = hooks.api()
    mods = hooks.public_modules()
    assert "rwd_env.mpc" in mods and "rwd_env.envs.core" in mods
    for m in mods:
        assert f"::: {m}\n" in text


def test_the_observation_table_is_the_layout():
    """One row per piece of observation_layout, with its slice."""
    from rwd_env.envs import observation_layout
    from rwd_env.envs.config import EnvConfig

    table = _hooks().observation("floor", history_steps="4", privileged="1")
    lay = observation_layout(EnvConfig(history_steps=4, privileged=True))
    rows = [r for r in table.splitlines()[2:]]
    assert len(rows) == len(lay)
    for r, p in zip(rows, lay, strict=True):
        assert r.startswith(f"| `{p['name']}` | {p['start']}:{p['stop']} |")


def test_the_info_table_names_every_info_key():
    """Each key of a real step's info is a row (a key without a description fails)."""
    import gymnasium as gym
    import numpy as np

    table = _hooks().info_keys("floor")
    env = gym.make("RemoteWireDrive-v0")
    env.reset(seed=0)
    info = env.step(np.zeros(4, np.float32))[4]
    for k in info:
        if not k.startswith("reward_"):
            assert f"| `{k}` |" in table, k


def test_the_reward_table_has_every_term_with_its_weight():
    from rwd_env.envs.config import FLOOR_TERMS, RewardWeights

    table = _hooks().rewards("floor")
    for t in FLOOR_TERMS:
        assert f"| `{t}` | {getattr(RewardWeights(), t):g} |" in table


def test_the_arguments_table_has_every_env_config_field():
    import dataclasses

    from rwd_env.envs.config import EnvConfig

    table = _hooks().env_args("floor")
    for f in dataclasses.fields(EnvConfig):
        assert f"| `{f.name}` |" in table


def test_a_generated_table_replaces_its_marker():
    out = _hooks().expand("before\n<!-- gen: rewards task=midair -->\nafter")
    assert "<!-- gen" not in out and "| `tracking` |" in out


def test_an_unknown_generated_table_is_refused_by_name():
    with pytest.raises(KeyError, match="nope"):
        _hooks().expand("<!-- gen: nope -->")


def test_the_runner_limits_table_has_every_motor_config_field_with_its_comment():
    """Each MotorConfig field is a row; the tension limit's row says what it does."""
    import dataclasses

    from rwd_env.deploy.config import MotorConfig

    table = _hooks().motor_config()
    for f in dataclasses.fields(MotorConfig):
        assert f"| `{f.name}` |" in table
    assert "| `tension_limit` | 180 | N; above it the runner stops |" in table
