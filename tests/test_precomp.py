"""Pre-compensation baseline (third paper): identification, compensation math, tuner, reproduce."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ffgym.baselines.precomp.method import (
    ControllerModel,
    compensated_vff,
    identify_controller,
    inverse_pi,
    multisine,
    precomp_signals,
    torque_parts,
)
from ffgym.baselines.precomp.tuner import PreCompensation
from ffgym.benchmarks.experiments import reproduce_precomp as reproduce
from ffgym.cell import RobotCell
from ffgym.errors import ConfigError, FFGymError
from ffgym.feedforward import for_interface
from ffgym.metrics import all_metrics
from ffgym.parametrizations.precomp import pi_inverse
from ffgym.plant.servo import derive_gains
from ffgym.tasks import circle, custom_task
from ffgym.trials import Seeds, TrialRunner
from ffgym.tuning import TaskView

# a short circle on the third paper's controller (velocity interface, 150 Hz): ~1.6 s of run
SMALL = custom_task(
    circle((1.0, 0.0, 0.6), 0.06),
    speed=0.4,
    name="small-circle",
    accel=3.0,
    jerk=30.0,
    controller="comrade",
    kind="circle",
    size=0.12,
    settle=0.3,
)


@pytest.fixture(scope="module")
def cell() -> RobotCell:
    return RobotCell.make(SMALL)


def _loop(cell: RobotCell, tuner: PreCompensation, budget: int, seed: int = 0) -> int:
    runner = TrialRunner(
        cell_for=lambda t: cell,
        task=cell.task.name,
        budget=budget,
        objective="cart_mean_mm",
        seeds=Seeds(seed),
    )
    runner.drive(tuner)
    assert all(row["task"] == cell.task.name for row in runner.log)
    return runner.used


def test_multisine_band_limited_and_at_rest() -> None:
    dt, n = 1 / 900, 3600
    x = multisine(n, dt, np.array([0.02, 0.01]), band_hz=5.0, seed=3)
    assert x.shape == (n, 2)
    np.testing.assert_allclose(np.abs(x).max(axis=0), [0.02, 0.01], rtol=0.05)
    assert np.all(np.abs(x[[0, -1]]) < 1e-6)  # faded in and out: the robot starts and ends at rest
    spec = np.abs(np.fft.rfft(x[:, 0])) ** 2
    f = np.fft.rfftfreq(n, dt)
    assert spec[f > 7.0].sum() < 1e-3 * spec.sum()
    np.testing.assert_array_equal(x, multisine(n, dt, np.array([0.02, 0.01]), seed=3))
    assert not np.allclose(x[:, 0] / 0.02, x[:, 1] / 0.01)  # joints decorrelated


def test_inverse_pi_inverts_the_discrete_controller() -> None:
    rng = np.random.default_rng(0)
    dt = 1 / 900
    tau = np.cumsum(rng.standard_normal((500, 2)), axis=0) + 5.0
    model = ControllerModel(
        kp=np.ones(2),
        kv=np.array([3.0, 0.5]),
        ki=np.array([40.0, 9.0]),
        delay_pos=1,
        delay_vff=2,
        delay_torque=1,
        dt=dt,
        G=np.eye(2),
    )
    dw = inverse_pi(tau, model)
    integ = tau[0].copy()  # the controller's integrator holds the initial torque
    out = np.empty_like(tau)
    for k in range(len(tau)):  # forward: the servo kernel's PI law
        integ = integ + model.ki * dt * dw[k]
        out[k] = model.kv * dw[k] + integ
    np.testing.assert_allclose(out, tau, rtol=1e-10, atol=1e-10)
    # the precomp parametrisation's continuous-time inverse agrees to discretisation accuracy
    other = pi_inverse(tau, model.kv, model.ki, dt)
    assert np.max(np.abs(other - dw)) < 0.05 * np.max(np.abs(dw))


def test_identification_recovers_servo() -> None:
    # rigid gears (default-v1): the identified loop is then exactly the servo's
    cell = RobotCell.make(SMALL, "default-v1")
    ref = cell.reference
    speed = np.asarray(cell.nominal.robot.drives.joint_speed)
    ex = multisine(ref.n_samples, ref.dt, 0.0065 * speed, seed=1)
    rec = cell.run(for_interface("velocity", ref, v_ff=ref.qd + ex), seed=5)
    assert rec.fault is None
    m = identify_controller([rec], cell.nominal.G, ref.dt)
    # check only: the plant's actual gains are never an input of the method
    g = derive_gains(cell.nominal, cell.controller)
    np.testing.assert_allclose(m.kv, g.kv, rtol=0.05)
    np.testing.assert_allclose(m.ki, g.ki, rtol=0.08)
    np.testing.assert_allclose(m.kp, g.kp, rtol=0.03)
    # one cycle of transport delay; the velocity feedforward is aligned one more cycle; the
    # torque acts one cycle after the servo law
    assert (m.delay_pos, m.delay_vff, m.delay_torque) == (1, 2, 1)
    assert np.all(m.fit_r2 > 0.95)
    # with the model, the parametrisation reproduces Eq. 5 computed in motor coordinates
    tau_rb, tau_fr = torque_parts(ref, cell.nominal)
    p = precomp_signals(ref, cell.nominal, "velocity", m, 1e-3)
    np.testing.assert_allclose(p.tau_rb, tau_rb, atol=1e-6)
    s = np.full(6, 1.1)
    v_par = p.decode(np.concatenate([s, s, [1e-3]])).v_ff
    v_ref = compensated_vff(ref, tau_rb, tau_fr, m, s, s, 1e-3)
    dv = v_ref - ref.qd
    # joints 1-3 are uncoupled: same up to the PI discretisation; the wrist differs by the
    # coupling terms the joint-side diagonal model leaves out
    assert np.max(np.abs(v_par - v_ref)[:, :3]) < 0.05 * np.max(np.abs(dv[:, :3]))


def test_tuner_end_to_end_small_circle(cell: RobotCell) -> None:
    tuner = PreCompensation(n_excite=1, n_tune=4)
    used = _loop(cell, tuner, budget=10, seed=2)
    assert used == 5 and tuner.done()
    p = tuner.best()
    assert p.shape == (13,)
    s_rb, s_fr, delta = p[:6], p[6:12], p[12]
    # the friction scales move towards this plant draw's true / identified friction, the
    # rigid-body scales see the gearbox inertia the nominal model lacks
    from ffgym.config import nominal_params

    ident = nominal_params(cell.robot, cell.scenario, cell.plant_seed).coulomb
    true_ratio = np.asarray(cell.plant.true.coulomb) / np.asarray(ident)
    far = np.abs(true_ratio[:3] - 1.0) > 0.1
    assert np.all(np.sign(s_fr[:3] - 1.0)[far] == np.sign(true_ratio[:3] - 1.0)[far])
    assert np.all(s_rb[:3] > 1.0)
    assert 0.5e-3 < delta < 3e-3  # about the one-cycle (1.1 ms) command delay
    std = all_metrics(cell.run("standard", seed=99))
    comp = all_metrics(cell.run(tuner.feedforward(TaskView.of(cell)), seed=99))
    assert comp["fault"] is None
    assert comp["cart_mean_mm"] < std["cart_mean_mm"] / 3
    assert comp["cart_max_mm"] < std["cart_max_mm"] / 2
    # seeded: the same campaign gives the same result, bit for bit
    again = PreCompensation(n_excite=1, n_tune=4)
    _loop(cell, again, budget=10, seed=2)
    np.testing.assert_array_equal(again.best(), p)


def test_tuner_budget_and_interface_errors(cell: RobotCell) -> None:
    tuner = PreCompensation(n_excite=2, n_tune=15)
    assert _loop(cell, tuner, budget=2) == 2  # 1 excitation + 1 tuning run: still a result
    assert tuner.report()["runs"] == {"excite": 1, "tune": 1}
    with pytest.raises(ConfigError, match="position interface"):
        _loop(RobotCell.make(SMALL, interface="position"), PreCompensation(), budget=3)
    with pytest.raises(ConfigError):
        PreCompensation(no_such_field=1)
    with pytest.raises(FFGymError, match="--n-eval"):
        reproduce.main(["--n-eval", "0"])


def test_runs_in_the_harness() -> None:
    from ffgym.benchmarks.harness.suites import JobSpec
    from ffgym.benchmarks.harness.sweep import run_job

    out = run_job(
        JobSpec(
            suite="test",
            task="circle-v30-0.6",
            tuner="pre-compensation",
            seed=1,
            budget=3,
            objective="cart_mean_mm",
        )
    ).to_json()
    assert out["status"] == "ok", out["error"]
    assert out["n_runs"] == 3
    assert [t["purpose"] for t in out["trials"]] == ["excite", "excite", "tune"]
    ev = out["evals"][0]
    assert ev["tuned"]["cart_mean_mm"] < ev["standard"]["cart_mean_mm"] / 3


@pytest.mark.slow
def test_reproduce_meets_paper_claims(capsys: pytest.CaptureFixture[str]) -> None:
    assert reproduce.main(["--json", "--n-eval", "1"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["robot"] == "ir361"  # the paper's robot class
    assert data["runs_used"] == 17
    assert [c["case"] for c in data["cases"]] == list(reproduce.CASES)
    for c in data["cases"]:
        # measured as the paper measured (forward kinematics of the motor encoders)
        assert c["d_mean_with_encoder_mm"] * 3 <= c["d_mean_without_encoder_mm"], c
        assert c["d_max_with_encoder_mm"] * 2 <= c["d_max_without_encoder_mm"], c
        # and better on the true motion too
        assert c["d_mean_with_mm"] * 1.5 <= c["d_mean_without_mm"], c
