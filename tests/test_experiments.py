"""The experiment scripts' own logic: the pipeline's resumable identification cache and the
floor check's verdict."""

import json

from rwd_env.experiments import pipeline_floor, pipeline_midair
from rwd_env.params import PhysicsParams
from rwd_env.sysid import CALIBRATION_WALKING_SCALE


def test_identify_all_resumes_from_its_cache_and_redoes_a_changed_robot(tmp_path,
                                                                       monkeypatch):
    """Robots already in the cache (the same truth) are not identified again; a robot whose
    truth differs from the cached one is; the cache then holds every robot in order."""
    calls = []

    def fake(job):
        calls.append(job[0])
        return {"robot": job[0], "truth": job[1], "wall_s": 0.0,
                "log_walking_scale": CALIBRATION_WALKING_SCALE}

    monkeypatch.setattr(pipeline_midair, "identify_robot", fake)
    truths = pipeline_midair.draw_robots(3, seed=1)
    cache = tmp_path / "identified.json"
    first = pipeline_midair.identify_all(truths, cache, workers=1)
    assert calls == [0, 1, 2] and [e["robot"] for e in first] == [0, 1, 2]
    calls.clear()
    again = pipeline_midair.identify_all(truths, cache, workers=1)
    assert calls == [] and again == first
    truths[1] = PhysicsParams()
    pipeline_midair.identify_all(truths, cache, workers=1)
    assert calls == [1]
    saved = json.loads(cache.read_text())
    assert [e["robot"] for e in saved] == [0, 1, 2]
    assert PhysicsParams.from_dict(saved[1]["truth"]) == PhysicsParams()


def test_floor_check_calls_worse_only_an_interval_wholly_on_the_worse_side():
    """'higher' figures are worse only when the whole interval is below 0, 'lower' ones
    only when it is above 0; context figures never."""
    w = pipeline_floor._worse
    assert w("higher", -0.3, -0.1) and not w("higher", -0.3, 0.1)
    assert w("lower", 0.1, 0.3) and not w("lower", -0.1, 0.3)
    assert not w("closer to 0", 1.0, 2.0) and not w("context: the room", 1.0, 2.0)
