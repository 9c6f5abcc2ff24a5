"""Gymnasium environments: API conformance, exactness against the CLI, faults, determinism."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import ffgym  # noqa: F401  (registers the ids)
from ffgym.cell import RobotCell
from ffgym.envs import ENV_IDS, FAULT_SCORE, LATEST_IDS
from ffgym.errors import ConfigError
from ffgym.metrics import all_metrics, objective
from ffgym.tracker import TrackerSpec
from ffgym.trials import fault_score, measured_run

ZERO48 = np.zeros(48, np.float32)
ZERO24 = np.zeros(24, np.float32)
#: ffgym/LinearPath-v0, zero action, reset(seed=0): -rmse of the true motion, measured on the
#: plant of this release before v1 existed (a change of the default plant moves it: update it
#: with that change, never for an env change)
V0_LINEAR_ZERO_SEED0 = -1.9834960816976628
#: the same run's rmse of the encoder measurement (the harness's score of the trial)
V1_LINEAR_ZERO_SEED0 = -1.7237070832273182
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_ids_registered_on_import() -> None:
    ids = {k for k in gym.registry if k.startswith("ffgym/")}
    names = ("LinearPath", "CircularPath", "PathTuning", "PathTuningILC")
    assert ids == set(ENV_IDS) == {f"ffgym/{n}-v{v}" for n in names for v in (0, 1, 2, 3)}
    assert set(LATEST_IDS) == {f"ffgym/{n}-v3" for n in names}


#: the first paper's tasks as ffgym 0.4 defined them (the digests its job files recorded, under
#: the names ``linear`` and ``circle``): what the -v2 ids keep
DIGESTS_0_4 = {
    "linear": "449ceea0decd9d6cfa4121272d8eb15d71733b4fb673807aaea147a3bd679e1d",
    "circle": "1a7b7c0a11f1ea486590316b1e32631300dd6d5fb8c52455891930619ef7ce03",
}


def test_each_version_runs_its_paths_and_older_ids_keep_theirs() -> None:
    """v3 runs the first paper's paths as calibrated in ffgym 0.5; v2 keeps them as ffgym 0.4
    defined them (the digests 0.4 recorded), v0/v1 that on the earlier profile (their committed
    rewards below still hold)."""
    import dataclasses

    from ffgym.tasks import get_task

    for name, task in (("LinearPath", "linear"), ("CircularPath", "circle")):
        v2 = get_task(f"{task}-v2")
        bare = dataclasses.replace(
            v2, name=task, description=v2.description.removesuffix(" (ffgym 0.4)")
        )
        assert bare.digest() == DIGESTS_0_4[task]
        assert get_task(task).digest() != DIGESTS_0_4[task]
        for v, (accel, jerk), own in (
            (0, (10.0, 100.0), f"{task}-a10"),
            (1, (10.0, 100.0), f"{task}-a10"),
            (2, (12.5, 125.0), f"{task}-v2"),
            (3, (16.0, 160.0), task),
        ):
            env = gym.make(f"ffgym/{name}-v{v}")
            t = env.unwrapped.slots[0].cell.task
            assert (t.name, t.accel, t.jerk) == (own, accel, jerk), (name, v)
            assert t.path == get_task(own).path and t.rotation == get_task(own).rotation
            env.close()
    assert get_task("circle").path != get_task("circle-v2").path
    assert get_task("linear").rotation != get_task("linear-v2").rotation


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_gymnasium_and_sb3(env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a checker warning is a failure
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_make_vec_async() -> None:
    envs = gym.make_vec("ffgym/LinearPath-v1", num_envs=2, vectorization_mode="async")
    try:
        obs, _ = envs.reset(seed=[1, 2])
        assert obs.shape == (2, 24) and obs.dtype == np.float32
        obs, rew, term, trunc, info = envs.step(np.zeros((2, 24), np.float32))
        assert term.all() and not trunc.any() and np.all(np.isfinite(rew))
        assert rew[0] != rew[1]  # different seeds -> different noise
        assert info["noise_seed"][0] != info["noise_seed"][1]
        # nested metric dicts are batched per key by the vector env
        np.testing.assert_array_equal(rew, -info["measured_metrics"]["rmse"])
    finally:
        envs.close()


def test_v0_reward_unchanged() -> None:
    """The -v0 ids keep their reward (the true objective) and their flat info keys."""
    env = gym.make("ffgym/LinearPath-v0")
    env.reset(seed=0)
    _, reward, *_, info = env.step(ZERO24)
    assert reward == V0_LINEAR_ZERO_SEED0 == -info["rmse"]
    extra = {"fault_time", "faulted", "refused", "objective_value", "params", "action_clipped"}
    metric_names = set(all_metrics(env.unwrapped.slots[0].cell.run("standard", seed=0)))
    assert set(info) == metric_names | extra | {"noise_seed", "task"}
    with pytest.raises(ConfigError, match="-v1"):
        gym.make("ffgym/LinearPath-v0", reward_source="measured")


def test_v1_reward_is_the_measured_objective() -> None:
    """v1 rewards what the harness scores a trial by (the objective of the encoder
    measurement, through the trial loop's functions); reward_source="true" the true motion."""
    env = gym.make("ffgym/LinearPath-v1", record=True)
    env.reset(seed=0)
    _, reward, *_, info = env.step(ZERO24)
    assert info["reward_source"] == "measured" and info["measured_source"] == "encoder"
    assert reward == V1_LINEAR_ZERO_SEED0 == -info["measured_metrics"]["rmse"]
    assert reward == -info["objective_value"]
    seed, cell = info["noise_seed"], env.unwrapped.slots[0].cell
    harness = fault_score(measured_run(info["record"], cell, None, seed), objective("rmse"))
    assert reward == -harness
    assert info["metrics"] == all_metrics(cell.run("standard", seed=seed))
    assert info["measurement"].tracker is None
    # the same run scored on the truth: the v0 number
    env = gym.make("ffgym/LinearPath-v1", reward_source="true")
    env.reset(seed=0)
    _, reward, *_, info = env.step(ZERO24)
    assert info["reward_source"] == "true"
    assert reward == -info["metrics"]["rmse"] == V0_LINEAR_ZERO_SEED0
    assert info["measured_metrics"]["rmse"] == -V1_LINEAR_ZERO_SEED0
    with pytest.raises(ConfigError, match="reward_source"):
        gym.make("ffgym/LinearPath-v1", reward_source="encoder")


def test_v1_tracker_reward() -> None:
    env = gym.make("ffgym/CircularPath-v1", objective="max_path_error", tracker=True, record=True)
    env.reset(seed=3)
    _, reward, *_, info = env.step(ZERO24)
    assert info["measured_source"] == "tracker" and info["measurement"].tracker is not None
    cell, seed = env.unwrapped.slots[0].cell, info["noise_seed"]
    meas = measured_run(info["record"], cell, TrackerSpec(), seed)
    assert reward == -fault_score(meas, objective("max_path_error"))
    assert reward == -info["measured_metrics"]["path_max_mm"]
    assert info["measured_metrics"]["path_max_mm"] != info["metrics"]["path_max_mm"]


def test_task_file_accepted_by_make() -> None:
    f = EXAMPLES / "weld-seam.toml"
    env = gym.make("ffgym/PathTuning-v1", task_file=str(f), parametrization="vff-poly")
    obs, info = env.reset(seed=0)
    assert info["task"] == "weld-seam" and env.observation_space.contains(obs)
    _, reward, *_, info = env.step(ZERO24)
    assert info["fault"] is None and reward == -info["measured_metrics"]["rmse"]
    env = gym.make("ffgym/PathTuning-v1", task_file=[f, f], parametrization="vff-poly")
    assert env.unwrapped.task_names == ["weld-seam", "weld-seam"]
    with pytest.raises(ConfigError, match="empty"):
        gym.make("ffgym/PathTuning-v1", task_file=[])


def test_zero_action_is_the_standard_controller_cli() -> None:
    env = gym.make("ffgym/LinearPath-v0")  # the line on its earlier profile: linear-a10
    env.reset(seed=11)
    _, reward, *_, info = env.step(np.zeros(24, np.float32))
    seed = info["noise_seed"]
    std = all_metrics(RobotCell.make("linear-a10").run("standard", seed=seed))
    for k, v in std.items():
        assert info[k] == v, k
    assert reward == -std["rmse"]
    # and exactly what the CLI prints for that seed
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "ffgym.cli",
            "run",
            "linear-a10",
            "--feedforward",
            "standard",
            "--seed",
            str(seed),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    cli = json.loads(out.stdout)
    # JSON floats round-trip exactly: the same numbers, bit for bit
    for k in ("rmse", "joint_rmse_mrad", "path_max_mm", "cart_mean_mm", "contour_max_mm"):
        assert cli[k] == info[k], k


@pytest.mark.parametrize(
    "kw",
    [
        dict(task="lange-path1", parametrization="fir"),
        dict(task="circle-h40-0.6", parametrization="precomp"),
    ],
)
def test_zero_action_standard_other_interfaces(kw: dict) -> None:
    env = gym.make("ffgym/PathTuning-v0", **kw)
    env.reset(seed=5)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
    std = all_metrics(RobotCell.make(kw["task"]).run("standard", seed=info["noise_seed"]))
    assert info["path_max_mm"] == std["path_max_mm"] and info["rmse"] == std["rmse"]


def test_nan_and_inf_actions_raise_naming_entries() -> None:
    env = gym.make("ffgym/LinearPath-v0").unwrapped
    env.reset(seed=0)
    a = np.zeros(24, np.float32)
    a[3], a[17] = np.nan, np.inf
    with pytest.raises(ValueError, match=r"3 \(u3_j1\) = nan.*17 \(u1_j5\) = inf"):
        env.step(a)
    with pytest.raises(ValueError, match="24 entries"):
        env.step(np.zeros(5, np.float32))


def test_out_of_bounds_action_is_clipped_and_flagged() -> None:
    env = gym.make("ffgym/LinearPath-v0").unwrapped
    env.reset(seed=0)
    a = np.zeros(24, np.float32)
    a[1] = 3.0  # u1_j1, far past +1
    *_, info = env.step(a)
    p = env.slots[0].param
    assert info["action_clipped"] is True
    assert info["params"][1] == p.high[1] and np.all(info["params"][2:] == p.default[2:])
    env.reset(seed=0)
    *_, info = env.step(np.zeros(24, np.float32))
    assert info["action_clipped"] is False


def test_faulted_run_gives_finite_penalty() -> None:
    # legal signals (within the published joint speed) hardly make the servo diverge; a run
    # the controller stops is built directly (the env's reward function is the same)
    from ffgym.envs.common import finite_reward, run_info
    from ffgym.record import FeedforwardSignals

    cell = RobotCell.make("linear")
    ref = cell.reference
    rec = cell.run(FeedforwardSignals(ref.q, 25.0 * ref.qd, np.zeros_like(ref.q)), seed=0)
    info = run_info(rec)
    assert info["faulted"] and rec.fault is not None
    assert finite_reward(rec, info["rmse"]) == -FAULT_SCORE


def test_signals_beyond_the_published_limits_are_refused_not_run() -> None:
    env = gym.make("ffgym/PathTuning-v0", task="linear", parametrization_kwargs={"bound": 50.0})
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.ones(48, np.float32))
    assert reward == -FAULT_SCORE and terminated and info["refused"]
    assert (
        info["fault"].startswith("refused: v_ff at joint ")
        and "exceeds the joint speed" in (info["fault"])
    )
    assert env.observation_space.contains(obs)


def test_seeded_determinism_and_fresh_noise() -> None:
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-0.5, 0.5, 48).astype(np.float32) for _ in range(2)]
    results = []
    for _ in range(2):
        env = gym.make("ffgym/PathTuningILC-v0", n_trials=2)
        obs0, _ = env.reset(seed=123)
        trace = [obs0]
        for a in actions:
            obs, r, term, trunc, info = env.step(a)
            trace += [obs, np.array([r])]
        assert term  # K = 2 trials done
        results.append(trace)
    for x, y in zip(*results):
        np.testing.assert_array_equal(x, y)
    r1, r2 = results[0][2][0], results[0][4][0]
    assert r1 != r2  # different actions and fresh noise per trial
    # the second observation carries the first trial's errors
    env = gym.make("ffgym/PathTuningILC-v0", n_trials=2).unwrapped
    names = env.observation_names
    o = results[0][1]
    assert o[names.index("trial_fraction")] == 0.5
    assert o[names.index("prev_rmse_j1_mrad")] > 0.1
    np.testing.assert_allclose(o[names.index("prev_action_0") :], actions[0], rtol=1e-6)
    assert np.all(results[0][0][24:] == 0)


def test_task_list_sampled_with_np_random_and_options() -> None:
    env = gym.make("ffgym/PathTuning-v0", task=["linear", "circle"]).unwrapped
    seen = {env.reset(seed=s)[1]["task"] for s in range(8)}
    assert seen == {"linear", "circle"}
    a = [env.reset(seed=s)[1]["task"] for s in range(8)]
    assert a == [env.reset(seed=s)[1]["task"] for s in range(8)]
    obs, info = env.reset(options={"task": "circle"})
    assert info["task"] == "circle" and obs[1] == 1.0  # kind_circle
    with pytest.raises(ConfigError, match="interfaces"):
        gym.make("ffgym/PathTuning-v0", task=["linear", "lange-path1"])
    with pytest.raises(ConfigError, match="different size"):
        gym.make("ffgym/PathTuning-v0", task=["linear", "circle"], parametrization="sequence")
    with pytest.raises(ConfigError, match="unknown objective"):
        gym.make("ffgym/LinearPath-v0", objective="nope")


def test_objective_record_and_render() -> None:
    env = gym.make(
        "ffgym/CircularPath-v0", objective="max_path_error", record=True, render_mode="rgb_array"
    )  # v0: the reward of the true motion, flat info
    env.reset(seed=0)
    blank = env.render()
    assert blank.dtype == np.uint8 and blank.ndim == 3
    _, reward, *_, info = env.step(np.zeros(24, np.float32))
    assert reward == -info["path_max_mm"] and info["record"].fault is None
    img = env.render()
    assert img.dtype == np.uint8 and img.shape[2] == 3 and img.std() > 0


def test_ppo_smoke_64_steps_docs_example() -> None:
    """The SB3 example of docs/envs.md runs as written (PPO, 64 steps on LinearPath-v0)."""
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "envs.md").read_text()
    code = doc.split("```python\n", 1)[1].split("```", 1)[0]
    assert "PPO" in code and "total_timesteps=64" in code and len(code.strip().splitlines()) <= 13
    assert "torch.set_num_threads(1)" in code
    ns: dict = {}
    exec(compile(code, "docs/envs.md", "exec"), ns)
    assert ns["model"].num_timesteps == 64
    assert ns["terminated"] and np.isfinite(ns["reward"]) and ns["info"]["fault"] is None


def test_measure_env_overhead_keys() -> None:
    from ffgym.envs.perf import measure_env_overhead

    r = measure_env_overhead(n=2)  # the performance table's figure: of LinearPath-v3
    assert set(r) == {"env_steps_per_s", "bare_runs_per_s", "overhead_pct"}
    assert r["env_steps_per_s"] > 0 and r["bare_runs_per_s"] > 0


def test_every_id_passes_its_own_version_number() -> None:
    from ffgym.envs.registration import ENV_SPECS

    for env_id, (_, kwargs) in ENV_SPECS.items():
        assert kwargs["version"] == int(env_id.rsplit("-v", 1)[1]), env_id
