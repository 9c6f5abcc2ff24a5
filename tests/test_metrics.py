"""Known answers of the metrics (ffgym/metrics.py) and of the servo gain design
(ffgym/plant/servo.py) on synthetic records: no plant, no README calibration block.

The synthetic task: 2 joints, 100 samples of 10 ms, rest before the motion to 0.2 s, the
programmed motion to 0.7 s, the settling tail after it; the desired TCP runs along x (tangent
x), the geometric path is that line.
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from ffgym import metrics as M
from ffgym.record import FeedforwardSignals, MeasuredRun, Reference, RunRecord, TrackerData

N, DT, NJ = 100, 0.01, 2
K0, K1 = 20, 70  # samples of the motion: [K0, K1)
PAPER = (
    "cart_mean_mm",
    "cart_max_mm",
    "cart_rms_mm",
    "path_rms_mm",
    "path_max_mm",
    "tracking_rms_mm",
    "contour_max_mm",
)


def _reference(**kw: Any) -> Reference:
    t = np.arange(N) * DT
    x = np.clip((t - K0 * DT) / ((K1 - K0) * DT), 0, 1)  # 0 -> 1 m along x during the motion
    tcp = np.stack([x, np.zeros(N), np.full(N, 0.5)], axis=1)
    q = np.stack([x, -x], axis=1)
    zeros = np.zeros((N, NJ))
    geo = np.stack([np.linspace(-0.5, 1.5, 401), np.zeros(401), np.full(401, 0.5)], axis=1)
    return Reference(
        task="synthetic",
        dt=DT,
        t=t,
        q=q,
        qd=zeros,
        qdd=zeros,
        qddd=zeros,
        tcp=tcp,
        tangent=np.tile([1.0, 0.0, 0.0], (N, 1)),
        geometry=geo,
        motion_start=K0 * DT,
        motion_end=K1 * DT,
        **kw,
    )


def _record(
    ref: Reference,
    joint_err: np.ndarray | None = None,
    cart_err: np.ndarray | None = None,
    n: int = N,
) -> RunRecord:
    """A plant record whose true motion is the reference plus the given errors (first ``n``
    samples: a run the controller stopped is shorter). Error = desired - actual for joints
    (the metrics' sign), actual - desired for the TCP."""
    je = np.zeros((N, NJ)) if joint_err is None else joint_err
    ce = np.zeros((N, 3)) if cart_err is None else cart_err
    q = (ref.q - je)[:n]
    tcp = (ref.tcp + ce)[:n]
    z = np.zeros((n, NJ))
    ff = FeedforwardSignals(ref.q, ref.qd, np.zeros((N, NJ)))
    return RunRecord(ref, ff, "synthetic", "std", "velocity", 0, q, z, tcp, q, z, z, z, z)


def _measured(rec: RunRecord, tracker: TrackerData | None = None) -> MeasuredRun:
    z = np.zeros_like(rec.q)
    return MeasuredRun(
        rec.reference, rec.feedforward, "std", "velocity", rec.q_meas, z, z, z, z, rec.tcp,
        tracker=tracker,
    )  # fmt: skip


def _only(samples: slice | np.ndarray, value: np.ndarray, width: int) -> np.ndarray:
    e = np.zeros((N, width))
    e[samples] = value
    return e


OUTSIDE = np.r_[0:K0, K1:N]  # the rest before the motion and the settling tail


@pytest.mark.parametrize("kind", ["true", "measured"])
def test_error_at_rest_and_in_the_tail_is_not_measured(kind: str) -> None:
    ref = _reference()
    rec = _record(
        ref,
        joint_err=_only(OUTSIDE, np.array([0.01, -0.02]), NJ),
        cart_err=_only(OUTSIDE, np.array([0.0, 0.003, 0.001]), 3),
    )
    m = M.all_metrics(rec if kind == "true" else _measured(rec))
    assert m["rmse"] == 0.0 and m["joint_rmse_mrad"] == [0.0, 0.0]
    assert m["joint_max_mrad"] == [0.0, 0.0]
    for name in PAPER:
        assert m[name] == pytest.approx(0.0, abs=1e-12), name
    # the tail is reported apart: the error at the last sample, never settled
    assert m["settle_residual_mm"] == pytest.approx(np.hypot(3.0, 1.0), rel=1e-12)
    assert m["settling_time_s"] == pytest.approx((N - K1) * DT, rel=1e-12)


@pytest.mark.parametrize("kind", ["true", "measured"])
def test_a_constant_error_inside_the_motion_is_exactly_that_error(kind: str) -> None:
    ref = _reference()
    inside = slice(K0, K1)
    c = np.array([0.002, -0.005])  # rad
    rec = _record(ref, joint_err=_only(inside, c, NJ))
    m = M.all_metrics(rec if kind == "true" else _measured(rec))
    assert m["joint_rmse_mrad"] == pytest.approx([2.0, 5.0], rel=1e-12)
    assert m["joint_max_mrad"] == pytest.approx([2.0, 5.0], rel=1e-12)
    assert m["rmse"] == pytest.approx(np.sqrt((2.0**2 + 5.0**2) / 2), rel=1e-12)
    # a TCP offset of 1.5 mm across the path (y): the path error, no tracking error
    rec = _record(ref, cart_err=_only(inside, np.array([0.0, 0.0015, 0.0]), 3))
    m = M.all_metrics(rec if kind == "true" else _measured(rec))
    for name in ("cart_mean_mm", "cart_max_mm", "cart_rms_mm", "path_rms_mm", "path_max_mm"):
        assert m[name] == pytest.approx(1.5, rel=1e-9), name
    assert m["contour_max_mm"] == pytest.approx(1.5, rel=1e-9)
    assert m["tracking_rms_mm"] == pytest.approx(0.0, abs=1e-12)
    assert m["settle_residual_mm"] == 0.0 and m["settling_time_s"] == 0.0
    # 0.8 mm along the path (x): the tracking error, no path error
    rec = _record(ref, cart_err=_only(inside, np.array([0.0008, 0.0, 0.0]), 3))
    m = M.all_metrics(rec)
    assert m["tracking_rms_mm"] == pytest.approx(0.8, rel=1e-9)
    assert m["cart_mean_mm"] == pytest.approx(0.8, rel=1e-9)
    assert m["path_rms_mm"] == pytest.approx(0.0, abs=1e-12)
    assert m["path_max_mm"] == pytest.approx(0.0, abs=1e-12)


def test_mean_rms_and_max_are_over_the_samples_of_the_window() -> None:
    ref = _reference()
    d = np.zeros((N, 3))
    d[K0 : K0 + 10, 1] = 0.004  # 4 mm on 10 of the 50 samples of the motion
    m = M.all_metrics(_record(ref, cart_err=d))
    assert m["cart_max_mm"] == pytest.approx(4.0, rel=1e-9)
    assert m["cart_mean_mm"] == pytest.approx(4.0 * 10 / 50, rel=1e-9)
    assert m["cart_rms_mm"] == pytest.approx(4.0 * np.sqrt(10 / 50), rel=1e-9)
    e = np.zeros((N, NJ))
    e[K1 - 1, 0] = 0.003  # the last sample of the motion counts; K1 is the tail's first
    e[K1, 1] = 0.5
    m = M.all_metrics(_record(ref, joint_err=e))
    assert m["joint_max_mrad"] == pytest.approx([3.0, 0.0], abs=1e-12)
    assert m["joint_rmse_mrad"][0] == pytest.approx(3.0 / np.sqrt(50), rel=1e-12)


def test_error_outside_a_periodic_tasks_measured_span_is_not_measured() -> None:
    """A periodic task measures its steady part only (``measure_start`` .. ``measure_end``)."""
    ref = _reference(measure_start=0.35, measure_end=0.55)  # samples [35, 55)
    lo, hi = 35, 55
    assert ref.motion_window() == slice(lo, hi)
    outside = np.r_[K0:lo, hi:K1]  # in the motion, outside the measured span
    rec = _record(
        ref,
        joint_err=_only(outside, np.array([0.01, 0.01]), NJ),
        cart_err=_only(outside, np.array([0.0, 0.002, 0.0]), 3),
    )
    m = M.all_metrics(rec)
    assert m["rmse"] == 0.0
    for name in PAPER:
        assert m[name] == pytest.approx(0.0, abs=1e-12), name
    rec = _record(
        ref,
        joint_err=_only(slice(lo, hi), np.array([0.001, 0.001]), NJ),
        cart_err=_only(slice(lo, hi), np.array([0.0, 0.002, 0.0]), 3),
    )
    m = M.all_metrics(rec)
    assert m["rmse"] == pytest.approx(1.0, rel=1e-12)
    assert m["cart_mean_mm"] == pytest.approx(2.0, rel=1e-9)
    assert m["path_max_mm"] == pytest.approx(2.0, rel=1e-9)


def test_settling_time_is_when_the_error_stays_within_the_band() -> None:
    ref = _reference()
    d = np.zeros((N, 3))
    d[K1 : K1 + 12, 1] = 0.0005  # 0.5 mm for 12 samples after the motion, then 0.05 mm
    d[K1 + 12 :, 1] = 0.00005
    m = M.all_metrics(_record(ref, cart_err=d))
    assert m["settling_time_s"] == pytest.approx(12 * DT, rel=1e-9)
    assert m["settle_residual_mm"] == pytest.approx(0.05, rel=1e-9)
    d[K1 + 3, 1] = 0.00005  # a dip into the band does not count: it must stay there
    assert M.settling_time_s(_record(ref, cart_err=d)) == pytest.approx(12 * DT, rel=1e-9)
    d[K1 + 12 :, 1] = 0.00005
    d[-1, 1] = 0.00007  # the residual is the last sample's error
    assert M.settle_residual_mm(_record(ref, cart_err=d)) == pytest.approx(0.07, rel=1e-9)


def test_an_error_exactly_on_the_band_is_within_it(monkeypatch: pytest.MonkeyPatch) -> None:
    ref = _reference()
    d = np.zeros((N, 3))
    d[:, 2] = 2.0**-10  # m: exact in binary, 0.9765625 mm
    monkeypatch.setattr(M, "SETTLE_BAND_MM", 0.9765625)
    assert M.settling_time_s(_record(ref, cart_err=d)) == 0.0
    d[-1, 2] = 2.0**-9  # out of the band at the very last sample: not settled in the record
    assert M.settling_time_s(_record(ref, cart_err=d)) == pytest.approx((N - K1) * DT)
    d[-1, 2], d[-2, 2] = 2.0**-10, 2.0**-9  # out until the last but one sample
    assert M.settling_time_s(_record(ref, cart_err=d)) == pytest.approx((N - 1 - K1) * DT)


def test_a_stopped_run_is_measured_over_its_samples_and_a_refused_one_is_nan() -> None:
    ref = _reference()
    c = np.array([0.001, 0.002])
    short = _record(ref, joint_err=np.tile(c, (N, 1)), n=K0 + 10)  # stopped mid-motion
    assert M.joint_rmse_mrad(short) == pytest.approx([1.0, 2.0], rel=1e-12)
    assert np.isnan(M.settle_residual_mm(short)) and np.isnan(M.settling_time_s(short))
    one = _record(
        ref, joint_err=np.tile(c, (N, 1)), cart_err=np.tile([0.0, 0.002, 0.0], (N, 1)), n=K0 + 1
    )  # one sample of the motion
    assert M.joint_rmse_mrad(one) == pytest.approx([1.0, 2.0], rel=1e-12)
    assert M.cart_mean_mm(one) == pytest.approx(2.0, rel=1e-9)
    assert M.joint_max_mrad(one) == pytest.approx([1.0, 2.0], rel=1e-12)
    before = _record(ref, n=K0)  # stopped before the motion: nothing measured
    assert np.isnan(M.rmse(before)) and np.isnan(M.cart_mean_mm(before))
    assert np.isnan(M.cart_max_mm(before)) and np.isnan(M.contour_max_mm(before))
    for per_joint in (M.joint_rmse_mrad(before), M.joint_max_mrad(before)):
        assert len(per_joint) == NJ and np.all(np.isnan(per_joint))  # one NaN per joint


def test_the_true_motion_and_the_measured_one_are_told_apart() -> None:
    """Elastic gears: the encoders (q_meas) see no error where the links (q) lag."""
    ref = _reference()
    rec = _record(ref, joint_err=_only(slice(K0, K1), np.array([0.004, 0.0]), NJ))
    rec = dataclasses.replace(rec, q_meas=ref.q.copy())
    assert M.joint_rmse_mrad(rec) == pytest.approx([4.0, 0.0], rel=1e-12)
    assert M.joint_rmse_mrad(_measured(rec)) == [0.0, 0.0]
    m = M.all_metrics(dataclasses.replace(rec, fault="stopped"))
    assert m["fault"] == "stopped" and m["max_path_error"] == m["path_max_mm"]


def test_contour_error_is_the_distance_to_the_nearest_segment() -> None:
    """A coarse L-shaped path (vertices only at its ends and its corner): the distance to the
    polyline, not to its nearest vertex, and clipped to the segments' ends."""
    geo = np.array([[0.0, 0.0, 0.5], [0.5, 0.0, 0.5], [1.0, 0.0, 0.5], [1.0, 1.0, 0.5]])
    ref = dataclasses.replace(_reference(), geometry=geo)
    pts = {  # TCP in the motion -> its distance to the path (m)
        (0.2, 0.003): 0.003,  # nearest vertex 0, on segment 0
        (0.3, -0.002): 0.002,  # nearest vertex 1, on segment 0 (behind it)
        (0.7, 0.001): 0.001,  # nearest vertex 1, on segment 1 (ahead of it)
        (0.8, -0.001): 0.001,  # nearest vertex 2 (the corner), on segment 1 (behind it)
        (1.004, 0.6): 0.004,  # beside the last segment
        (-0.003, 0.004): 0.005,  # before the start: to the first vertex (3-4-5)
        (1.003, 1.004): 0.005,  # past the end: to the last vertex (3-4-5)
    }
    for (x, y), want in pts.items():
        tcp = np.array(ref.tcp)
        tcp[K0:K1] = [x, y, 0.5]
        rec = dataclasses.replace(_record(ref), tcp=tcp)
        assert M.contour_max_mm(rec) == pytest.approx(want * 1e3, rel=1e-9), (x, y)


def _tracker(ref: Reference, t: np.ndarray, off: np.ndarray) -> TrackerData:
    """Tracker samples at ``t``: the desired TCP (interpolated) plus ``off`` m across (y)."""
    tcp_d = np.stack([np.interp(t, ref.t, ref.tcp[:, i]) for i in range(3)], axis=1)
    return TrackerData(t=t, tcp=tcp_d + np.stack([0 * t, off, 0 * t], axis=1), source="tracker")


def test_a_tracker_is_windowed_on_its_own_clock() -> None:
    """Tracker samples (1 kHz here, 10x the servo grid) inside the measured span count, the
    others do not; samples after the end of the record are not part of it; the desired TCP is
    interpolated to the tracker's time stamps."""
    ref = _reference()
    rec = _record(ref)
    t = np.round(np.arange(0, (N + 5) * DT, 1e-3), 12)  # a few samples past the record
    t0, t1, end = K0 * DT, K1 * DT, (N - 1) * DT
    off = np.where((t >= t0) & (t < t1), 0.001, 0.004)  # 1 mm inside, 4 mm outside
    off[np.isclose(t, t0)] = 0.002  # the first sample of the motion: inside
    off[np.isclose(t, t1)] = 0.003  # the first of the tail: outside the motion, in the tail
    off[np.isclose(t, end)] = 0.006  # the record's last sample
    off[t > end + 1e-9] = 0.009  # after the record: not measured
    meas = _measured(rec, _tracker(ref, t, off))
    assert M.source(meas) == "tracker" and M.source(rec) == "true"
    assert M.source(dataclasses.replace(meas, tracker=None)) == "encoder"
    m = M.all_metrics(meas)
    n_in = int(np.sum((t >= t0 - 1e-9) & (t < t1 - 1e-9)))
    assert m["cart_mean_mm"] == pytest.approx(1.0 + 1.0 / n_in, rel=1e-9)
    assert m["cart_max_mm"] == pytest.approx(2.0, rel=1e-9)
    assert m["path_max_mm"] == pytest.approx(2.0, rel=1e-9)
    assert m["settle_residual_mm"] == pytest.approx(6.0, rel=1e-9)
    assert m["settling_time_s"] == pytest.approx(end + DT - t1, rel=1e-9)  # never settled
    assert m["rmse"] == 0.0  # joint metrics stay the encoders'
    # the tail starts at the end of the motion: a last excursion there, then within the band
    off = np.zeros_like(t)
    off[np.isclose(t, t1)] = 0.003
    assert M.settling_time_s(_measured(rec, _tracker(ref, t, off))) == pytest.approx(1e-3)
    off[:] = 0.0
    off[(t > t0) & (t < t0 + 0.1)] = 0.003  # errors in the motion are not the tail's
    assert M.settling_time_s(_measured(rec, _tracker(ref, t, off))) == 0.0
    off[:] = 0.0
    off[np.isclose(t, end - 1e-3)] = 0.003  # out until the last but one tracker sample
    assert M.settling_time_s(_measured(rec, _tracker(ref, t, off))) == pytest.approx(end - t1)


def test_a_trackers_tangent_is_renormalised() -> None:
    """A path that turns: the tangent interpolated between servo samples is shorter than 1;
    the tracking error along the (renormalised) direction is the offset along it."""
    ref0 = _reference()
    th = np.linspace(0.0, np.pi, N)  # the direction turns by pi over the record
    tan = np.stack([np.cos(th), np.sin(th), 0 * th], axis=1)
    ref = dataclasses.replace(ref0, tangent=tan)
    t = np.round(np.arange(0, (N - 1) * DT + 1e-9, 5e-3), 12)  # between servo samples too
    tcp_d = np.stack([np.interp(t, ref.t, ref.tcp[:, i]) for i in range(3)], axis=1)
    u = np.stack([np.interp(t, ref.t, tan[:, i]) for i in range(3)], axis=1)
    assert np.linalg.norm(u, axis=1).min() < 1 - 1e-5  # interpolated: shorter than 1
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    tr = TrackerData(t=t, tcp=tcp_d + 0.001 * u, source="tracker")  # 1 mm along the motion
    m = M.all_metrics(_measured(_record(ref), tr))
    assert m["tracking_rms_mm"] == pytest.approx(1.0, rel=1e-9)
    assert m["path_max_mm"] == pytest.approx(0.0, abs=1e-9)


def test_objectives_by_name() -> None:
    ref = _reference()
    rec = _record(ref, cart_err=_only(slice(K0, K1), np.array([0.0, 0.001, 0.0]), 3))
    assert M.objective("rmse") is M.rmse and M.objective("max_path_error") is M.path_max_mm
    assert M.objective("cart_mean_mm")(rec) == pytest.approx(1.0, rel=1e-9)
    assert M.objective("settling_time_s") is M.settling_time_s
    from ffgym.errors import ConfigError

    for bad in ("joint_rmse_mrad", "joint_max_mrad", "nope"):
        with pytest.raises(ConfigError, match="unknown objective") as e:
            M.objective(bad)
        assert "known: rmse, max_path_error, cart_mean_mm, cart_max_mm," in str(e.value)
        assert "joint_" not in str(e.value).split("known:")[1]


def test_torque_residual_is_over_the_whole_run() -> None:
    ref = _reference()
    rec = _record(ref)
    tau = np.zeros((N, NJ))
    tau[:10, 0] = 2.0  # at rest, before the motion: it counts
    assert M.torque_residual_rmse(rec, tau) == pytest.approx([2.0 * np.sqrt(10 / N), 0.0])
    meas = dataclasses.replace(rec, tau_joint_meas=np.full((N, NJ), 0.5))
    longer = np.vstack([tau, np.full((7, NJ), 99.0)])  # a model of a longer run: cut to the record
    want = [np.sqrt((10 * 1.5**2 + (N - 10) * 0.5**2) / N), 0.5]
    assert M.torque_residual_rmse(meas, longer) == pytest.approx(want, rel=1e-12)


# --------------------------------------------------------------------------- servo gains


def _drives(n: int, servo_axis: tuple[int, ...] = (), scale: tuple[float, ...] = ()) -> Any:
    return SimpleNamespace(n=n, servo_axis=servo_axis, bandwidth_scale=scale)


def test_velocity_loop_bandwidth_of_a_known_inertia() -> None:
    """For a motor-side inertia J the velocity P gain kv = J 2 pi f_v makes the loop
    J w' = kv (w_cmd - w) a first-order lag of exactly f_v; the PI zero is at
    integral_corner_ratio f_v; the position gain is the controller's kp."""
    from ffgym.config import ControllerConfig
    from ffgym.plant.servo import derive_gains

    gear = np.array([100.0, 80.0, 50.0, 40.0, 30.0, 20.0])
    link_inertia = np.array([12.0, 9.0, 4.0, 0.2, 0.1, 0.05])  # kg m^2, joint side, at home
    nominal = SimpleNamespace(
        robot=SimpleNamespace(home=np.zeros(6), drives=_drives(6)),
        G=np.diag(gear),
        mass_matrix=lambda q: np.diag(link_inertia),
    )
    cfg = ControllerConfig()
    g = derive_gains(nominal, cfg)  # type: ignore[arg-type]
    J = link_inertia / gear**2
    np.testing.assert_allclose(g.inertia, J, rtol=1e-12)
    f_v = np.array([10.0, 10.0, 10.0, 12.0, 12.0, 12.0])  # the default controller's, Hz
    assert cfg.velocity_bandwidth_hz == tuple(f_v)
    np.testing.assert_allclose(g.kv, J * 2 * np.pi * f_v, rtol=1e-12)
    np.testing.assert_allclose(g.kv / g.inertia / (2 * np.pi), f_v, rtol=1e-12)  # bandwidth
    np.testing.assert_allclose(g.ki / g.kv, 2 * np.pi * f_v * 0.25, rtol=1e-12)
    np.testing.assert_allclose(g.kp, [15.0, 15.0, 15.0, 18.0, 18.0, 18.0], rtol=0)
    # the loop's step response: 1 - exp(-1) of the step after one time constant 1 / (2 pi f_v)
    w, dt = 0.0, 1e-5
    tau_c = 1 / (2 * np.pi * f_v[0])
    for _ in range(round(tau_c / dt)):
        w += dt * g.kv[0] * (1.0 - w) / J[0]
    assert w == pytest.approx(1 - np.exp(-1), rel=1e-3)


def test_a_coupled_inertia_is_seen_through_the_gears() -> None:
    """Off-diagonal (coupled) inertia and a coupled gear matrix: the motor-side inertia is the
    diagonal of G^-T M G^-1."""
    from ffgym.config import ControllerConfig
    from ffgym.plant.servo import derive_gains

    Mq = np.array([[4.0, 1.0], [1.0, 2.0]])
    G = np.array([[50.0, 0.0], [-50.0, 40.0]])  # joint 2's motor also turns with joint 1
    nominal = SimpleNamespace(
        robot=SimpleNamespace(home=np.zeros(2), drives=_drives(2)), G=G, mass_matrix=lambda q: Mq
    )
    g = derive_gains(nominal, ControllerConfig())  # type: ignore[arg-type]
    Gi = np.linalg.inv(G)
    # by hand: G^-1 = [[1/50, 0], [1/40, 1/40]]
    assert Gi[1, 0] == pytest.approx(1 / 40) and Gi[0, 0] == pytest.approx(1 / 50)
    J11 = 4.0 / 50**2 + 2 * 1.0 / 50 / 40 + 2.0 / 40**2
    J22 = 2.0 / 40**2
    np.testing.assert_allclose(g.inertia, [J11, J22], rtol=1e-12)


def test_axis_tuning_maps_axes_and_scales_them() -> None:
    from ffgym.config import ControllerConfig
    from ffgym.plant.servo import axis_tuning

    cfg = ControllerConfig()
    bw, kp = axis_tuning(cfg, _drives(6))  # type: ignore[arg-type]
    assert list(bw) == [10.0, 10.0, 10.0, 12.0, 12.0, 12.0] and list(kp) == list(cfg.kp)
    # a 4-axis robot whose third axis is a hand axis, loops tuned to 0.5 / 0.8 on two axes
    bw, kp = axis_tuning(cfg, _drives(4, (0, 1, 3, 5), (1.0, 0.5, 0.8, 1.0)))  # type: ignore[arg-type]
    np.testing.assert_allclose(bw, [10.0, 5.0, 9.6, 12.0], rtol=1e-12)
    np.testing.assert_allclose(kp, [15.0, 7.5, 14.4, 18.0], rtol=1e-12)
    # an axis the tables lack is an error naming it, never the last entry reused
    from ffgym.errors import ConfigError

    with pytest.raises(ConfigError, match="axis 7 of this 8-axis robot needs entry 7"):
        axis_tuning(cfg, _drives(8))  # type: ignore[arg-type]


def test_lowpass_and_interpolation_known_answers() -> None:
    from ffgym.plant.servo import delay, ipo_interpolate, lowpass_alpha

    wdt = 2 * np.pi * 50.0 * 1e-3
    assert lowpass_alpha(50.0, 1e-3) == pytest.approx(wdt / (1 + wdt), rel=1e-15)
    x = np.stack([np.arange(9.0) ** 2, np.arange(9.0)], axis=1)
    y = ipo_interpolate(x, 4)  # knots at 0, 4, 8: chords between them
    np.testing.assert_allclose(y[:, 0], [0, 4, 8, 12, 16, 28, 40, 52, 64])
    np.testing.assert_allclose(y[:, 1], x[:, 1])  # a line is its own chord
    np.testing.assert_array_equal(ipo_interpolate(x, 1), x)
    z = ipo_interpolate(x[:7], 4)  # the last sample is a knot too
    assert z[-1, 0] == 36.0 and z[5, 0] == pytest.approx(16 + (36 - 16) / 2)
    np.testing.assert_array_equal(delay(x, 2)[:3, 1], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(delay(x, 2)[3:, 1], x[1:-2, 1])
    assert delay(x, 0) is x
