"""Tests of prism.personalize.sandbox: validation, compilation, output checks, isolation, trial runs.

The hostile corpus lives in tests/hostile_rewards/*.py (read as text, never imported); each file
declares the stage that must stop it and substrings its reason must contain.
"""
from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from prism.personalize.sandbox import (
    ALLOWED_IMPORTS,
    MAX_CHARS,
    RewardCrash,
    RewardError,
    RewardTimeout,
    RewardValidationError,
    SandboxedReward,
    TrialResult,
    compile_reward,
    field_shape,
    make_sample_state,
    sample_states,
    trial_run,
    trial_states,
    validate_source,
)
from prism.personalize.sandbox.samples import DEFAULT_TASK, SAMPLE_EVERY, SAMPLE_STEPS
from prism.sim import scene
from prism.tasks.specs import TASKS
from prism.tasks.state_api import CUBE_HALF, STATE_FIELDS, STATE_NAMES, TABLE_Z

HOSTILE_DIR = Path(__file__).parent / "hostile_rewards"
TRIAL_TIMEOUT_S = 1.5


def _load_hostile():
    cases = []
    for path in sorted(HOSTILE_DIR.glob("*.py")):
        code = path.read_text()
        stage = [ln.split(":", 1)[1].strip() for ln in code.splitlines() if ln.startswith("# expect-stage:")]
        reasons = [ln.split(":", 1)[1].strip() for ln in code.splitlines() if ln.startswith("# expect-reason:")]
        assert len(stage) == 1 and reasons, f"{path.name} lacks its expect-stage / expect-reason header"
        cases.append(pytest.param(code, stage[0], reasons, id=path.stem))
    return cases


HOSTILE = _load_hostile()

BENIGN = '''
"""A shaped pick-and-place reward (benign)."""
REACH_SCALE = 10.0
WEIGHTS = {"reach": 1.0, "lift": 2.0, "place": 3.0}
TARGET_OFFSET = np.array([0.0, 0.0, 0.025])


def distance(a, b):
    return np.linalg.norm(a - b, axis=-1)


def compute_reward(state: dict) -> tuple:
    reach = np.exp(-REACH_SCALE * distance(state["eef_pos"], state["cube_pos"]))
    lifted = np.clip((state["cube_height"] - 0.025) / 0.1, 0.0, 1.0) * state["grasped"]
    place = 1.0 - np.tanh(5.0 * distance(state["cube_pos"], state["target_pos"] + TARGET_OFFSET))
    smooth = -0.01 * sum(np.square(state["action"][:, i]) for i in range(6))
    squash = lambda x: np.minimum(x, 1.0)
    components = {
        "reach": WEIGHTS["reach"] * reach,
        "lift": WEIGHTS["lift"] * lifted,
        "place": WEIGHTS["place"] * squash(place),
        "smooth": smooth,
        "bias": 0.5,
    }
    total = np.zeros(state["eef_pos"].shape[0])
    for name, value in components.items():
        total = total + value
    return total, components
'''


def _benign_expected(s):
    reach = np.exp(-10.0 * np.linalg.norm(s["eef_pos"] - s["cube_pos"], axis=-1))
    lifted = np.clip((s["cube_height"] - 0.025) / 0.1, 0.0, 1.0) * s["grasped"]
    place = 1.0 - np.tanh(5.0 * np.linalg.norm(s["cube_pos"] - (s["target_pos"] + [0, 0, 0.025]), axis=-1))
    smooth = -0.01 * (s["action"][:, :6] ** 2).sum(axis=1)
    comps = {"reach": reach, "lift": 2.0 * lifted, "place": 3.0 * np.minimum(place, 1.0), "smooth": smooth,
             "bias": np.full(len(reach), 0.5)}
    return sum(comps.values()), comps


# ------------------------------------------------------------------------------------------
# hostile corpus
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("code,stage,reasons", HOSTILE)
def test_hostile_snippet_is_stopped(code, stage, reasons):
    errors = validate_source(code)
    if stage == "validation":
        assert errors, "validation accepted hostile code"
        assert all(e.startswith("line ") for e in errors)
        text = " | ".join(errors)
        with pytest.raises(RewardValidationError):
            compile_reward(code)
        result = trial_run(code, timeout_s=TRIAL_TIMEOUT_S)
        assert result.stage == "validation" and result.errors == errors
    else:
        assert errors == [], f"validation should pass so that the trial run is what stops it: {errors}"
        result = trial_run(code, timeout_s=TRIAL_TIMEOUT_S)
        text = result.reason
    if stage != "validation":
        assert isinstance(result, TrialResult)
        assert not result.ok
        assert result.stage == stage, result.reason
    for r in reasons:
        assert r.lower() in text.lower(), f"reason {r!r} missing from: {text}"


def test_hostile_corpus_covers_the_brief():
    names = {p.id for p in HOSTILE}
    for required in ("import_os", "open_file", "subclasses_escape", "getattr_trick", "np_load",
                     "nested_loop_timeout", "mutual_recursion", "absurd_numpy_allocation", "huge_numpy_allocation",
                     "nan_reward", "inf_component", "wrong_shape_2d", "zero_division",
                     "import_numpy_ctypeslib", "from_numpy_import_load", "import_numpy_alias", "math_escape"):
        assert required in names
    assert sum(1 for p in HOSTILE if p.values[1] == "validation") >= 30
    assert sum(1 for p in HOSTILE if p.values[1] != "validation") >= 20


def test_extremely_long_code_is_rejected():
    code = "def compute_reward(state):\n" + "    x = 1.0\n" * 3000 + "    return state['cube_height'], {}\n"
    assert len(code) > MAX_CHARS
    errors = validate_source(code)
    assert len(errors) == 1 and "characters long" in errors[0] and str(MAX_CHARS) in errors[0]
    assert validate_source(code, max_chars=len(code)) == []   # the limit is the only objection
    deep = "def compute_reward(state):\n    return " + "-" * 15000 + "state['cube_height'], {}\n"
    errs = validate_source(deep)
    assert errs and errs[0].startswith("line ")


def test_syntax_error_and_non_string():
    errs = validate_source("def compute_reward(state):\n    return (\n")
    assert len(errs) == 1 and "syntax error" in errs[0] and errs[0].startswith("line ")
    assert "must be a str" in validate_source(b"x")[0]  # type: ignore[arg-type]


def test_error_messages_name_line_and_construct():
    code = ("def compute_reward(state):\n"
            "    r = state['cube_height']\n"
            "    import os\n"
            "    while r.sum() > 0:\n"
            "        r = r - 1\n"
            "    return r, {}\n")
    errs = validate_source(code)
    assert len(errs) == 2 and errs[1] == "line 4: while loop is not allowed"
    assert errs[0].startswith("line 3: import statement is not allowed (import os): the only imports accepted")
    assert all(f"`{imp}`" in errs[0] for imp in ALLOWED_IMPORTS)


def test_bare_underscore_allowed_but_private_names_not():
    ok = "def compute_reward(state):\n    r = state['cube_height']\n    for _ in range(2):\n        r = r * 1.0\n    return r, {}\n"
    assert validate_source(ok) == []
    bad = "def compute_reward(state):\n    _r = state['cube_height']\n    return _r, {}\n"
    assert any("'_r' starts with an underscore" in e for e in validate_source(bad))


def test_trial_run_reports_runtime_line():
    code = "def compute_reward(state):\n    x = state['cube_height']\n    y = x[10 ** 6]\n    return x, {}\n"
    result = trial_run(code, timeout_s=TRIAL_TIMEOUT_S)
    assert result.stage == "runtime" and "IndexError at line 3" in result.reason


# ------------------------------------------------------------------------------------------
# benign code
# ------------------------------------------------------------------------------------------

def test_benign_code_validates_and_gives_correct_numbers():
    assert validate_source(BENIGN) == []
    fn = compile_reward(BENIGN)
    for n, seed in ((8, 0), (1, 3), (64, 5)):
        s = make_sample_state(n, seed=seed)
        before = {k: v.copy() for k, v in s.items()}
        reward, comps = fn(s)
        exp_reward, exp_comps = _benign_expected(s)
        assert reward.shape == (n,) and reward.dtype == np.float64
        np.testing.assert_allclose(reward, exp_reward, rtol=1e-12, atol=1e-12)
        assert list(comps) == ["reach", "lift", "place", "smooth", "bias"]
        for k, v in exp_comps.items():
            assert comps[k].shape == (n,) and comps[k].dtype == np.float64
            np.testing.assert_allclose(comps[k], v, rtol=1e-12, atol=1e-12)
        for k in s:                                 # the state is untouched and still writable
            np.testing.assert_array_equal(s[k], before[k])
            assert s[k].flags.writeable


def test_reward_alone_and_none_components():
    s = make_sample_state(4, seed=1)
    fn = compile_reward("def compute_reward(state):\n    return state['cube_height'] * 2.0\n")
    reward, comps = fn(s)
    np.testing.assert_allclose(reward, s["cube_height"] * 2.0)
    assert list(comps) == ["reward"]
    np.testing.assert_allclose(comps["reward"], reward)
    fn2 = compile_reward("def compute_reward(state):\n    return state['cube_height'], None\n")
    assert list(fn2(s)[1]) == ["reward"]
    fn3 = compile_reward("def compute_reward(state):\n    return state['cube_height'], {}\n")
    assert fn3(s)[1] == {}
    # booleans and ints are accepted and converted
    fn4 = compile_reward("def compute_reward(state):\n    return state['grasped'] > 0.5, {'n': 1}\n")
    r4, c4 = fn4(s)
    assert r4.dtype == np.float64 and set(np.unique(r4)) <= {0.0, 1.0}
    np.testing.assert_array_equal(c4["n"], np.ones(4))


def test_compile_reward_in_process_errors_are_reward_errors():
    s = make_sample_state(3, seed=2)
    fn = compile_reward("def compute_reward(state):\n    return state['cube_height'] / 0.0, {}\n")
    with pytest.raises(RewardError, match="non-finite"):
        fn(s)
    with pytest.raises(RewardValidationError) as ei:
        compile_reward("import os\ndef compute_reward(state):\n    return 0\n")
    assert len(ei.value.errors) == 1 and ei.value.errors[0].startswith("line 1: import statement is not allowed")
    with pytest.raises(RewardError, match="ZeroDivisionError"):
        compile_reward("X = 1 / 0\ndef compute_reward(state):\n    return state['cube_height'], {}\n")


def test_module_level_literal_constants_allowed():
    code = ("GOAL = np.array([0.5, 0.0, 0.1], dtype=np.float64)\nANGLE = np.deg2rad(15.0)\nSQRT2 = 2 ** 0.5\n"
            "NAMES = ('a', 'b')\nEPS: float = 1e-6\n"
            "def compute_reward(state):\n"
            "    d = np.linalg.norm(state['cube_pos'] - GOAL, axis=-1)\n"
            "    return -d * SQRT2 + ANGLE * 0.0 + EPS, {NAMES[0]: -d}\n")
    assert validate_source(code) == []
    s = make_sample_state(5, seed=4)
    r, c = compile_reward(code)(s)
    np.testing.assert_allclose(r, -np.linalg.norm(s["cube_pos"] - [0.5, 0.0, 0.1], axis=-1) * 2 ** 0.5 + 1e-6)


# ------------------------------------------------------------------------------------------
# isolated execution
# ------------------------------------------------------------------------------------------

def test_trial_run_benign():
    result = trial_run(BENIGN, timeout_s=5.0)
    assert result.ok and result.stage == "ok", result.reason
    assert result.component_names == ["reach", "lift", "place", "smooth", "bias"]
    states = trial_states()
    assert result.num_calls == len(states) == 2 * (SAMPLE_STEPS // SAMPLE_EVERY + 1)
    allr = np.concatenate([_benign_expected(s)[0] for s in states])
    assert result.reward_min == pytest.approx(allr.min())
    assert result.reward_max == pytest.approx(allr.max())
    assert result.reward_mean == pytest.approx(allr.mean())


def test_sandboxed_reward_matches_in_process_and_handles_layout_changes():
    fn = compile_reward(BENIGN)
    with SandboxedReward(BENIGN, timeout_s=5.0) as sb:
        for n, seed in ((16, 0), (16, 1), (3, 2), (16, 3)):
            s = make_sample_state(n, seed=seed)
            r1, c1 = sb(s)
            r2, c2 = fn(s)
            np.testing.assert_allclose(r1, r2, rtol=0, atol=0)
            assert list(c1) == list(c2)
            for k in c2:
                np.testing.assert_array_equal(c1[k], c2[k])
        # a subset of fields (new layout) and a float32 field work too
        s = make_sample_state(4, seed=9)
        small = {k: s[k] for k in ("eef_pos", "cube_pos", "target_pos", "cube_height", "grasped", "action")}
        small["cube_height"] = small["cube_height"].astype(np.float32)
        r, c = sb(small)
        np.testing.assert_allclose(r, fn(small)[0])
        assert sb.calls == 5 and sb.restarts == 0


def test_sandboxed_reward_fault_keeps_worker_and_timeout_restarts_it():
    code = ("def compute_reward(state):\n"
            "    total = 0.0\n"
            "    if state['step'][0] > 1000:\n"
            "        for i in range(100000):\n"
            "            for j in range(100000):\n"
            "                total += 1.0\n"
            "    if state['step'][0] < 0:\n"
            "        total = np.nan\n"
            "    return state['cube_height'] + total, {'h': state['cube_height']}\n")
    s = make_sample_state(8, seed=0)
    with SandboxedReward(code, timeout_s=1.0) as sb:
        r, c = sb(s)
        np.testing.assert_allclose(r, s["cube_height"])
        pid = sb._proc.pid
        bad = dict(s, step=np.full(8, -1.0))
        with pytest.raises(RewardError, match="non-finite"):
            sb(bad)
        assert sb._proc.pid == pid                  # faults of the code leave the worker running
        slow = dict(s, step=np.full(8, 5000.0))
        t0 = time.perf_counter()
        with pytest.raises(RewardTimeout, match="timed out"):
            sb(slow)
        assert time.perf_counter() - t0 < 5.0
        r, c = sb(s)                                # restarted transparently
        np.testing.assert_allclose(c["h"], s["cube_height"])
        assert sb.restarts == 1 and sb._proc.pid != pid
        # a worker killed from outside: the next call reports the crash, the one after restarts
        os.kill(sb._proc.pid, signal.SIGKILL)
        sb._proc.join(5)
        with pytest.raises(RewardCrash, match="SIGKILL"):
            sb(s)
        r, c = sb(s)
        np.testing.assert_allclose(r, s["cube_height"])
        assert sb.restarts == 2
    if Path("/dev/shm").is_dir():                   # the shared-memory files are unlinked at once
        assert not list(Path("/dev/shm").glob("prism-reward-*"))


def test_sandboxed_reward_without_restart_stays_dead():
    code = ("def compute_reward(state):\n"
            "    total = 0\n"
            "    for i in range(100000):\n"
            "        for j in range(100000):\n"
            "            total += 1\n"
            "    return state['cube_height'] + total, {}\n")
    sb = SandboxedReward(code, timeout_s=0.5, restart=False)
    try:
        with pytest.raises(RewardTimeout):
            sb(make_sample_state(2))
        with pytest.raises(RewardCrash, match="dead"):
            sb(make_sample_state(2))
    finally:
        sb.close()
    with pytest.raises(RewardValidationError):
        SandboxedReward("import os\n")


def test_trial_run_reports_module_definition_failure():
    code = "SCALE = 1 / 0\n\ndef compute_reward(state):\n    return state['cube_height'] * SCALE, {}\n"
    assert validate_source(code) == []
    result = trial_run(code, timeout_s=TRIAL_TIMEOUT_S)
    assert result.stage == "compile" and "ZeroDivisionError" in result.reason


@pytest.mark.skipif(not Path("/proc/self/limits").exists(), reason="needs Linux /proc")
def test_sandboxed_worker_cannot_write_files(tmp_path):
    # the AST rules already forbid file access; this checks the worker's own limit (RLIMIT_FSIZE = 0)
    # and address-space limit by looking at /proc of the live worker.
    with SandboxedReward("def compute_reward(state):\n    return state['cube_height'], {}\n") as sb:
        sb(make_sample_state(2))
        limits = Path(f"/proc/{sb._proc.pid}/limits").read_text()
    fsize = [ln for ln in limits.splitlines() if ln.startswith("Max file size")][0].split()
    assert fsize[3] == "0" and fsize[4] == "0"
    addr = [ln for ln in limits.splitlines() if ln.startswith("Max address space")][0].split()
    assert addr[3] != "unlimited" and int(addr[3]) < 64 * 2 ** 30


def test_sandboxed_per_call_overhead_is_small(capsys):
    code = ("def compute_reward(state):\n"
            "    d = np.linalg.norm(state['eef_to_cube'], axis=-1)\n"
            "    return 1.0 - np.tanh(5.0 * d), {'reach': 1.0 - np.tanh(5.0 * d)}\n")
    s = make_sample_state(256, seed=0)
    fn = compile_reward(code)
    with SandboxedReward(code) as sb:
        for _ in range(30):
            sb(s)
        t0 = time.perf_counter()
        for _ in range(300):
            sb(s)
        sandboxed = (time.perf_counter() - t0) / 300
    t0 = time.perf_counter()
    for _ in range(300):
        fn(s)
    inproc = (time.perf_counter() - t0) / 300
    with capsys.disabled():
        print(f"\n[sandbox] 256 envs x {len(s)} fields: in-process {inproc * 1e6:.0f} us/call, "
              f"sandboxed {sandboxed * 1e6:.0f} us/call")
    assert sandboxed < 0.02                          # generous bound: shared CPUs are noisy


# ------------------------------------------------------------------------------------------
# sample states
# ------------------------------------------------------------------------------------------

def _check_state_api(s, n):
    assert STATE_NAMES <= set(s)                     # plus whatever else the environment produces
    for f in STATE_FIELDS:
        assert s[f.name].shape == (n,) + field_shape(f.shape), f.name
        assert s[f.name].dtype == np.float64 and np.isfinite(s[f.name]).all(), f.name
    for k, v in s.items():
        assert v.shape[:1] == (n,) and v.dtype.kind in "biuf", k


def test_make_sample_state_shapes_and_consistency():
    s = make_sample_state(6, seed=3)
    _check_state_api(s, 6)
    np.testing.assert_allclose(s["eef_to_cube"], s["cube_pos"] - s["eef_pos"])
    np.testing.assert_allclose(s["cube_to_target"], s["target_pos"] - s["cube_pos"])
    np.testing.assert_allclose(np.linalg.norm(s["eef_quat"], axis=-1), 1.0)
    np.testing.assert_allclose(np.linalg.norm(s["cube_up"], axis=-1), 1.0)
    np.testing.assert_allclose(np.cos(s["cube_tilt"]), s["cube_up"][:, 2], atol=1e-9)
    assert (s["max_tilt"] >= s["cube_tilt"]).all()
    assert ((s["gripper_opening"] >= 0) & (s["gripper_opening"] <= 0.0801)).all()
    assert set(np.unique(s["finger_contacts"])) <= {0.0, 1.0, 2.0}
    assert ((s["step"] >= 0) & (s["step"] < s["horizon"])).all()
    assert len(np.unique(s["step"])) > 1                 # rows from different moments of the rollout
    again = make_sample_state(6, seed=3)
    other = make_sample_state(6, seed=4)
    assert all(np.array_equal(s[k], again[k]) for k in s)
    assert not np.array_equal(s["cube_pos"], other["cube_pos"])
    assert field_shape("()") == () and field_shape("(3,)") == (3,) and field_shape("(2, 3)") == (2, 3)


@pytest.mark.parametrize("task", sorted(TASKS))
def test_sample_states_come_from_the_real_environment(task):
    spec = TASKS[task]
    seq = sample_states(task, 8, seed=0)
    assert len(seq) == SAMPLE_STEPS // SAMPLE_EVERY + 1
    for s in seq:
        _check_state_api(s, 8)
        # the pad and the cupboard do not move: the reset distribution and the scene hold throughout
        assert ((s["target_pos"][:, 0] >= spec.target_x[0]) & (s["target_pos"][:, 0] <= spec.target_x[1])).all()
        assert ((s["target_pos"][:, 1] >= spec.target_y[0]) & (s["target_pos"][:, 1] <= spec.target_y[1])).all()
        np.testing.assert_allclose(s["target_pos"][:, 2], TABLE_Z)
        np.testing.assert_array_equal(s["cupboard_pos"], np.broadcast_to(scene.CUPBOARD_POS, (8, 3)))
        np.testing.assert_allclose(s["horizon"], spec.horizon)
    first = seq[0]
    np.testing.assert_array_equal(first["step"], 0.0)
    cube = first["cube_pos"]
    assert ((cube[:, 0] >= spec.cube_x[0]) & (cube[:, 0] <= spec.cube_x[1])).all()
    assert ((cube[:, 1] >= spec.cube_y[0]) & (cube[:, 1] <= spec.cube_y[1])).all()
    np.testing.assert_allclose(cube[:, 2], TABLE_Z + CUBE_HALF, atol=1e-9)
    np.testing.assert_allclose(first["cube_tilt"], 0.0, atol=1e-6)
    np.testing.assert_array_equal(first["grasped"], 0.0)
    assert len(np.unique(cube[:, 0])) == 8                # eight different resets
    # the rollout moves on from the reset: every kept state is SAMPLE_EVERY steps later
    assert [int(s["step"].max()) for s in seq] == list(range(0, SAMPLE_STEPS + 1, SAMPLE_EVERY))
    if spec.name != "Reach":                              # the expert grasps and lifts the cube
        assert (seq[-1]["grasped"] > 0.5).sum() >= 4
        assert (seq[-1]["cube_height"] > CUBE_HALF + 0.02).sum() >= 4


def test_sample_states_are_cached_copies():
    t0 = time.perf_counter()
    a = sample_states(DEFAULT_TASK, 8, seed=0)
    b = sample_states(DEFAULT_TASK, 8, seed=0)
    assert time.perf_counter() - t0 < 1.0                 # first build included (usually ~0.1 s)
    for sa, sb in zip(a, b):
        assert sa.keys() == sb.keys()
        for k in sa:
            np.testing.assert_array_equal(sa[k], sb[k])
            assert sa[k] is not sb[k] and sa[k].flags.writeable
    a[0]["cube_pos"][:] = 99.0                            # a caller's changes stay its own
    assert (sample_states(DEFAULT_TASK, 8, seed=0)[0]["cube_pos"] < 1.0).all()
    with pytest.raises(ValueError, match="num_envs"):
        sample_states(DEFAULT_TASK, 0)
    one = trial_states()
    assert [len(s["step"]) for s in one] == [8] * len(a) + [1] * len(a)


# ------------------------------------------------------------------------------------------
# imports written out of habit
# ------------------------------------------------------------------------------------------

HABITUAL = """from __future__ import annotations

import math
from typing import Dict, Tuple

import numpy as np

ANGLE = math.radians(15.0)
HALF_PI = math.pi / 2


def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    import numpy as np
    return np.linalg.norm(a - b, axis=-1)


def compute_reward(state: Dict[str, np.ndarray]) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    scale: float = math.sqrt(4.0) * math.exp(0.0)
    reach = np.exp(-scale * distance(state["eef_pos"], state["cube_pos"]))
    upright = np.cos(np.minimum(state["cube_tilt"], HALF_PI)) - math.cos(ANGLE)
    return reach + upright, {"reach": reach, "upright": upright}
"""


def test_habitual_imports_pass_validation_and_trial():
    assert validate_source(HABITUAL) == []
    s = make_sample_state(5, seed=2)
    reward, comps = compile_reward(HABITUAL)(s)
    reach = np.exp(-2.0 * np.linalg.norm(s["eef_pos"] - s["cube_pos"], axis=-1))
    upright = np.cos(np.minimum(s["cube_tilt"], np.pi / 2)) - np.cos(np.radians(15.0))
    np.testing.assert_allclose(reward, reach + upright)
    np.testing.assert_allclose(comps["upright"], upright)
    result = trial_run(HABITUAL, timeout_s=5.0)
    assert result.ok, result.reason
    assert result.component_names == ["reach", "upright"]
    benign = "import numpy as np\n" + BENIGN
    assert validate_source(benign) == []
    result = trial_run(benign, timeout_s=5.0)
    assert result.ok and result.component_names == ["reach", "lift", "place", "smooth", "bias"], result.reason


@pytest.mark.parametrize("line,hint", [
    ("import os", "the only imports accepted"),
    ("import sys, numpy as np", "(import sys)"),
    ("from numpy import load", "use np.<name> instead"),
    ("from numpy.lib import format", "use np.<name> instead"),
    ("import numpy.ctypeslib", "(import numpy.ctypeslib)"),
    ("import numpy", "`import numpy as np`"),
    ("import numpy as npy", "`import numpy as np`"),
    ("import math as m", "write `import math`"),
    ("from math import sqrt", "use math.<name> instead"),
    ("from typing import *", "name the types"),
    ("from typing import NoSuchType", "typing has no name 'NoSuchType'"),
    ("from typing import Any as np", "the name 'np' is reserved"),
    ("from typing import _alias", "underscore"),
    ("from __future__ import division", "the only imports accepted"),
    ("from . import helpers", "the only imports accepted"),
])
def test_other_imports_are_rejected_with_what_is_allowed(line, hint):
    code = f"{line}\n\ndef compute_reward(state):\n    return state['cube_height'], {{}}\n"
    errs = validate_source(code)
    assert errs and all(e.startswith("line 1: import statement is not allowed") for e in errs), errs
    assert hint in " | ".join(errs)
    with pytest.raises(RewardValidationError):
        compile_reward(code)


def test_math_is_restricted_like_np():
    def errs(body):
        return " | ".join(validate_source(f"import math\n\ndef compute_reward(state):\n{body}"))
    assert "math.factorial is not allowed" in errs("    return state['cube_height'] + math.factorial(9), {}\n")
    assert "'math' may only be used as math.<function>" in errs("    m = math\n    return state['cube_height'], {}\n")
    assert "the name 'math' may not be assigned" in errs("    math = 1\n    return state['cube_height'], {}\n")
    assert "'__dict__' starts with an underscore" in errs("    return math.__dict__, {}\n")
    assert "math.sqrt.x is not allowed" in errs("    return math.sqrt.x, {}\n")
    assert "'Dict' (imported from typing) may only be used in annotations" in " | ".join(validate_source(
        "from typing import Dict\n\ndef compute_reward(state):\n    d = Dict\n    return state['cube_height'], {}\n"))
    # math works on numbers; on arrays the error says to use np
    fn = compile_reward("import math\n\ndef compute_reward(state):\n    return math.sqrt(state['cube_height']), {}\n")
    with pytest.raises(RewardError, match="use np.<function> on arrays"):
        fn(make_sample_state(3))
    # the name math holds only the allowed members, whatever the validator let through
    from prism.personalize.sandbox import MATH_ALLOWED
    from prism.personalize.sandbox.compile import restricted_math
    m = restricted_math()
    assert {k for k in vars(m)} == set(MATH_ALLOWED) and not hasattr(m, "factorial")
