"""RL baselines: each algorithm trains for a handful of steps and is evaluated through the harness.

Fast: tiny training sets (one or two short custom paths), a few dozen env steps, a harness job
with one held-out path. The committed models are checked (if present) in the slow test.
"""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from ffgym.baselines.rl.common import ActionMap, read_meta
from ffgym.benchmarks.experiments.rl.env import EnvConfig, make_env, training_tasks
from ffgym.benchmarks.experiments.rl.train import load_hyperparams, main
from ffgym.benchmarks.harness.suites import Condition, JobSpec
from ffgym.benchmarks.harness.sweep import run_job
from ffgym.envs.common import plant_version
from ffgym.errors import ConfigError, FFGymError

FAST_TASKS = "rl-line-v40-0.6,rl-circle-v20-1.0"
MODELS = Path(__file__).parents[1] / "ffgym/baselines/rl/models"


def _job(tuner: str, heldout: str = "circle-v30-0.6") -> JobSpec:
    return JobSpec(
        suite="rl-test",
        task="lange-path2",
        tuner=tuner,
        seed=0,
        budget=6,
        objective="max_path_error",
        interface="velocity",
        heldout=(Condition(heldout, heldout),),
        robot="kr6",  # the generalization suite's robot, the v1 models' (hyperparams/*.yml)
    )


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """PPO, SAC and TD3 trained for a handful of steps (each step is one plant run)."""
    root = tmp_path_factory.mktemp("rl")
    out: dict[str, Path] = {}
    for algo, steps in (("ppo", 16), ("sac", 12), ("td3", 12)):
        d = root / algo
        extra = ["--hyperparams", str(_tiny_yaml(root, algo))]
        assert (
            main(
                [
                    algo,
                    "--tasks",
                    FAST_TASKS,
                    "--steps",
                    str(steps),
                    "--seed",
                    "1",
                    "--out",
                    str(d),
                    "--quiet",
                    *extra,
                ]
            )
            == 0
        )
        out[algo] = d
    return out


def _tiny_yaml(root: Path, algo: str) -> Path:
    """The committed YAML with rollouts / learning starts shrunk to a handful of steps."""
    import yaml

    src = yaml.safe_load(
        (
            Path(__file__).parents[1]
            / "ffgym/benchmarks/experiments/rl/hyperparams"
            / f"{algo}.yml"
        ).read_text()
    )
    for block in src.values():
        if algo == "ppo":
            block.update(n_steps=8, batch_size=4, n_epochs=1)
        else:
            block.update(learning_starts=4, batch_size=4)
    p = root / f"{algo}.yml"
    p.write_text(yaml.safe_dump(src))
    return p


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_train_writes_model_meta_logs_plot(trained: dict[str, Path], algo: str) -> None:
    d = trained[algo]
    for f in (
        "model.zip",
        "meta.json",
        "progress.csv",
        "episodes.csv",
        "learning_curve.png",
        "vecnormalize.pkl",
    ):
        assert (d / f).exists(), f
    meta = read_meta(d)
    assert meta["algo"] == algo and meta["train_steps"] >= 12
    # every env step is a plant run, plus one standard run per training task (relative reward)
    assert meta["train_runs"] == meta["train_steps"] + 2
    assert list((d / "checkpoints").glob("*.zip"))
    # trained on the v1 env, rewarded by the encoder measurement, on today's default plant
    assert meta["env"]["env_id"] == "ffgym/PathTuning-v1" and meta["reward_source"] == "encoder"
    assert meta["plant_version"] == plant_version("default", "kr6")
    head = (d / "episodes.csv").read_text().splitlines()[:2]
    assert head[0] == "step,task,reward,objective,true_objective,faulted,trial"
    assert head[1].split(",")[4] != ""  # the true objective beside the measured one


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_tuner_through_harness(trained: dict[str, Path], algo: str) -> None:
    tuner = f"ffgym.baselines.rl.tuner:{algo.upper()}Tuner"
    from ffgym.baselines.rl import tuner as T

    cls = getattr(T, f"{algo.upper()}Tuner")
    orig = cls.__init__.__defaults__
    cls.__init__.__defaults__ = (str(trained[algo]),)  # same process: run_job builds the tuner
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", T.StalePlantWarning)  # trained on today's plant
            r = run_job(_job(tuner)).to_json()
    finally:
        cls.__init__.__defaults__ = orig
    assert r["status"] == "ok", r["error"]
    assert r["n_runs"] == 0  # zero-shot: no runs on the job's task
    assert r["train_runs"] == read_meta(trained[algo])["train_runs"]
    assert r["parametrization"] == "vff-poly" and len(r["best_params"]) == 24
    assert [e["condition"] for e in r["evals"]] == ["train", "circle-v30-0.6"]
    for e in r["evals"]:
        assert e["tuned"]["fault"] is None and np.isfinite(e["improvement_pct"]["rmse"])


def test_ilc_training_and_tuner(tmp_path: Path) -> None:
    """The update-law variant: trains on the ILC env and iterates K trials in the harness."""
    import yaml

    y = _tiny_yaml(tmp_path, "sac")
    data = yaml.safe_load(y.read_text())
    data["ffgym/PathTuningILC-v1"]["env_kwargs"] = {"n_trials": 3, "n_profile": 4}
    y.write_text(yaml.safe_dump(data))
    d = tmp_path / "sac-ilc"
    assert (
        main(
            [
                "sac",
                "--env",
                "PathTuningILC",
                "--tasks",
                "rl-line-v40-0.6",
                "--steps",
                "9",
                "--out",
                str(d),
                "--hyperparams",
                str(y),
                "--quiet",
            ]
        )
        == 0
    )
    from ffgym.baselines.rl.tuner import SACILCTuner

    orig = SACILCTuner.__init__.__defaults__
    SACILCTuner.__init__.__defaults__ = (str(d),)
    try:
        r = run_job(_job("ffgym.baselines.rl.tuner:SACILCTuner")).to_json()
    finally:
        SACILCTuner.__init__.__defaults__ = orig
    assert r["status"] == "ok", r["error"]
    assert r["n_runs"] == 3  # K trials on the job's task, each counted
    assert [t["purpose"] for t in r["trials"]] == ["tune"] * 3


def test_action_map_and_config_errors() -> None:
    amap = ActionMap()
    names = [f"u{l}_j{j + 1}" for j in range(6) for l in range(4)]
    u = amap.to_normalized(np.ones(6), names)
    assert u.shape == (24,) and np.allclose(u[2::4], 0.3) and np.count_nonzero(u) == 6
    with pytest.raises(ConfigError, match="select none"):
        ActionMap(entries=("zz",)).indices(names)
    with pytest.raises(ConfigError, match="held-out"):
        training_tasks("linear")
    with pytest.raises(ConfigError, match="no block"):
        load_hyperparams("ppo", "ffgym/LinearPath-v0")
    # the v0 blocks keep the v1 settings on the robot the v0 models were trained on
    v0 = load_hyperparams("sac", "ffgym/PathTuning-v0")
    v1 = load_hyperparams("sac", "ffgym/PathTuning-v1")
    assert (v0.pop("robot"), v1.pop("robot")) == ("ffr14", "kr6") and v0 == v1
    # every registered id of the two generic envs has its block; v2 and v3 train as v1 does
    from ffgym.envs import ENV_IDS

    for algo in ("ppo", "sac", "td3"):
        for env_id in [i for i in ENV_IDS if i.startswith("ffgym/PathTuning")]:
            assert load_hyperparams(algo, env_id)["n_timesteps"], (algo, env_id)
        for env in ("PathTuning", "PathTuningILC"):
            v1, v2, v3 = (load_hyperparams(algo, f"ffgym/{env}-v{v}") for v in (1, 2, 3))
            assert v1 == v2 == v3, (algo, env)
    with pytest.raises(FFGymError, match="invalid choice: 'a2c'"):
        main(["a2c"])
    with pytest.raises(ConfigError, match="no trained model"):
        from ffgym.baselines.rl.tuner import PPOTuner

        PPOTuner(model="/nonexistent")


def test_wrapped_env_spaces_and_reward() -> None:
    env = make_env(EnvConfig(tasks=["rl-line-v40-0.6"]))
    obs, _ = env.reset(seed=0)
    assert env.action_space.shape == (6,) and obs.shape == (24,)
    _, r, term, _, info = env.step(np.zeros(6, np.float32))
    assert term and abs(r) < 0.05  # the zero action is the standard controller: r ~ 0
    assert info["raw_reward"] == pytest.approx(-info["objective_value"])
    # the relative reward's standard comes from the same source as the reward: measured
    assert info["objective_value"] == info["measured_metrics"]["rmse"]
    std = env.standard["rl-line-v40-0.6"]
    assert r == pytest.approx(1 - info["objective_value"] / std)


def test_committed_models_record_their_plant() -> None:
    """Every committed model says which plant it was trained on (scenario, robot, hash)."""
    metas = sorted(MODELS.glob("*/meta.json"))
    assert len(metas) >= 9
    for f in metas:
        pv = json.loads(f.read_text()).get("plant_version")
        assert isinstance(pv, dict) and {"scenario", "hash"} <= set(pv), f.parent.name
        assert pv["scenario"] and pv["hash"], f.parent.name
        # ... and it is today's: a change of the scenario, the robot or a controller fails here
        # until the models are retrained (ffgym train, docs/rl.md)
        assert pv == plant_version(pv["scenario"], pv["robot"]), f.parent.name


def test_plant_version_covers_the_controllers(monkeypatch: pytest.MonkeyPatch) -> None:
    """A servo retuned between training and use is another plant for a model."""
    from ffgym.config import controller

    before = plant_version("default", "kr6")
    krc1 = controller.CONTROLLERS["krc1"]
    monkeypatch.setitem(controller.CONTROLLERS, "krc1", krc1.replace(integral_corner_ratio=0.2))
    assert plant_version("default", "kr6")["hash"] != before["hash"]


def _ctx(task: str = "lange-path2"):  # type: ignore[no-untyped-def]
    from ffgym.cell import RobotCell
    from ffgym.trials import Seeds, TrialRunner

    cell = RobotCell.make(task, interface="velocity")
    runner = TrialRunner(
        cell_for=lambda t: cell,
        task=task,
        budget=1,
        objective="rmse",
        seeds=Seeds(0),
        parametrization="vff-poly",
    )
    return runner.context()


def test_tuner_warns_on_another_plant(
    trained: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from ffgym.baselines.rl.tuner import SACTuner, StalePlantWarning, plant_mismatch

    ctx = _ctx()
    assert plant_mismatch(read_meta(trained["sac"]), ctx.view) is None
    d = tmp_path / "stale"
    shutil.copytree(trained["sac"], d, ignore=shutil.ignore_patterns("checkpoints"))
    t = SACTuner(model=d)
    stale = {"scenario": "default", "robot": "kr6", "hash": "0" * 64}
    monkeypatch.setitem(t.policy.meta, "plant_version", stale)
    with pytest.warns(StalePlantWarning, match="trained on plant default on kr6 .000000000000"):
        t.setup(ctx)
    assert t.plant_note is not None and "retrain" in t.plant_note
    monkeypatch.delitem(t.policy.meta, "plant_version")
    with pytest.warns(StalePlantWarning, match="records no plant version"):
        t.setup(ctx)
    # a job on another robot than the model's is another plant too
    monkeypatch.setitem(t.policy.meta, "plant_version", plant_version("default", "kr6"))
    with pytest.warns(StalePlantWarning, match="today.s is default on ffr14"):
        t.setup(_ctx("lange-path2-ffr14"))


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_committed_models_load(algo: str) -> None:
    from ffgym.baselines.registry import make_tuner

    d = Path(__file__).parents[1] / "ffgym/baselines/rl/models" / f"{algo}-pathtuning-s0"
    if not (d / "model.zip").exists():
        pytest.skip("no committed model")
    t = make_tuner(algo, model=d.name)  # the default model is resolved per job seed in setup
    assert t.train_runs == json.loads((d / "meta.json").read_text())["train_runs"]
