"""Learning of the second paper (Lange & Hirzinger): optimal commands and the FIR controller.

Everything lives on the interpolation grid (the ``knots`` the controller samples, 12 ms on the
KRC1) and in motor coordinates ``theta = G q`` (rad at the motor, ``G`` =
``robot.drives.motor_matrix()``, the coordinates of the ``fir`` parametrisation), where the
servo loops close and the hand axes decouple (Section 2.3).

* :func:`measure`: the errors a user measures on one run (encoder positions only): motor errors
  ``e(k, j) = theta_d - theta_meas`` at the knots, and the two path-error components ``e_p(k)``
  perpendicular to the desired direction of motion (Section 3.2) with their Jacobian ``J_p(k)``
  of Eq. 10 (from motor errors to path errors, nominal kinematics at ``q_d(k)``).
* :func:`command_correction`: one inverse-Kalman-filter step for one of the four criteria
  ``rms-joint`` (Eq. 2), ``max-joint`` (Eq. 2 + Eq. 8), ``rms-path`` (Eq. 9 + Eq. 11, p = 2),
  ``max-path`` (Eq. 9 + Eq. 11 + Eq. 8, alpha = 8).
* :class:`FIRTrainer`: Eq. 4 + Eq. 6 trained by a recursive Kalman filter on learned commands.
* :func:`score`: the measured criterion a stage minimises (for "until no further improvement").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from ffgym.baselines.lange.kalman import (
    ImpulseModel,
    InversePrior,
    RecursiveKF,
    identify,
    inverse_kf,
    max_error_sigma,
)
from ffgym.errors import ConfigError
from ffgym.feedforward import for_interface
from ffgym.parametrizations.sequence import apply_correction, ipo_knots
from ffgym.record import FeedforwardSignals, MeasuredRun

if TYPE_CHECKING:
    from ffgym.tuning import TaskView

Criterion = Literal["rms-joint", "max-joint", "rms-path", "max-path"]
CRITERIA: tuple[Criterion, ...] = ("rms-joint", "max-joint", "rms-path", "max-path")


@dataclass(frozen=True)
class LangeConfig:
    """Learning parameters (the paper's values where it gives them).

    ``excitation``: std of the white command noise of the identification runs (joint rad);
    ``step_factor`` / ``smooth_factor``: prior std of a correction / of the change between two
    neighbouring corrections, in units of the current rms error of the axis (the smoothing of
    Section 2.2); ``alpha``: Eq. 8 exponent; ``e_min_ratio``: Eq. 8 floor e_min / e_max;
    ``w_path``: Eq. 11 weights of the two path-error components; ``fir_prior``: prior std of a
    FIR weight around its previous value (dimensionless).
    """

    n_g: int = 10
    lead: int = 1
    n_d: int = 15
    n_c: int = 15
    excitation_runs: int = 3
    excitation: float = 2e-3
    bias_drift: float = 1e-2
    step_factor: float = 2.0
    # the paper smooths the commands "to assure convergence in spite of model inaccuracies" and
    # gives no amount: this is the lightest smoothing past which the learned commands of path 1
    # stop improving (the sweep in docs/lange.md); 1.0 (heavier) left their maximum 1.4x higher
    smooth_factor: float = 3.0
    alpha: float = 8.0
    e_min_ratio: float = 0.2
    w_path: tuple[float, float] = (1.0, 1.0)
    fir_prior: float = 0.3
    # the paper ends each step "when no further improvement can be reached" (``patience``);
    # ``stage_runs`` only caps a stage that keeps improving
    stage_runs: int = 20
    patience: int = 2  # a stage ends after this many runs without improvement
    # Eq. 6 couplings: "wrist" (the paper's: the robot's own hand-axis gear train, from its
    # coupling matrix; on FFR14 motor 5 from 4, motor 6 from 4 and 5) or "all" (every motor
    # from every other one, for robots whose arm axes are coupled too)
    couplings: str = "wrist"

    def coupling_pairs(
        self, n: int, coupling: np.ndarray | None = None
    ) -> tuple[tuple[int, int], ...]:
        if self.couplings == "wrist":
            from ffgym.parametrizations.fir import WRIST_COUPLINGS, coupled_axes

            if coupling is not None:
                return coupled_axes(coupling)
            return WRIST_COUPLINGS if n >= 6 else ()
        return tuple((j, j1) for j in range(1, n + 1) for j1 in range(1, n + 1) if j != j1)

    def __post_init__(self) -> None:
        if self.n_g < 1 or self.n_d < 1 or self.excitation_runs < 2 or self.stage_runs < 1:
            raise ConfigError("lange: n_g, n_d, stage_runs >= 1 and excitation_runs >= 2 required")
        if not (self.step_factor > 0 and self.smooth_factor > 0):
            raise ConfigError("lange: step_factor and smooth_factor must be > 0")
        if self.couplings not in ("wrist", "all"):
            raise ConfigError(f"lange: couplings must be 'wrist' or 'all', got {self.couplings!r}")


# --------------------------------------------------------------------------- frames
class MotorFrame:
    """Conversions between the servo grid (joint rad) and the knot grid (motor rad) of a cell."""

    def __init__(self, cell: TaskView) -> None:
        self.cell = cell
        self.ref = cell.reference
        self.G = np.asarray(cell.nominal.robot.drives.motor_matrix(), float)
        self.Ginv = np.linalg.inv(self.G)
        self.gear = np.diag(self.G).copy()
        self.knots = ipo_knots(self.ref.n_samples, cell.controller.ipo_every)
        self.base = for_interface("position", self.ref)
        self.theta_d = self.ref.q[self.knots] @ self.G.T
        self._tangent_basis = _perp_basis(self.ref.tangent[self.knots])
        J = np.stack([cell.nominal.jacobian(q)[:3] for q in self.ref.q[self.knots]])  # (M, 3, n)
        # Eq. 10: path-error components from motor errors, J_p = N^T J_pos G^-1
        self.jac_path = np.einsum("kal,kaj,jm->klm", self._tangent_basis, J, self.Ginv)

    @property
    def n_knots(self) -> int:
        return len(self.knots)

    def theta(self, q: np.ndarray) -> np.ndarray:
        return q[self.knots] @ self.G.T

    def signals(self, dtheta: np.ndarray) -> FeedforwardSignals:
        """Standard commands plus a motor correction at the knots, linear in between (what the
        controller does with knots), as command path and the velocity feedforward it implies."""
        dq = dtheta @ self.Ginv.T
        k = np.arange(self.ref.n_samples)
        corr = np.stack([np.interp(k, self.knots, dq[:, j]) for j in range(dq.shape[1])], axis=1)
        return apply_correction(self.base, "position", corr, self.ref.dt)


def _perp_basis(t: np.ndarray) -> np.ndarray:
    """Two unit vectors (M, 3, 2) perpendicular to each tangent (M, 3)."""
    a = np.where(np.abs(t[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    n1 = np.cross(t, a)
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 = np.cross(t, n1)
    return np.stack([n1, n2], axis=2)


@dataclass(frozen=True)
class Measurement:
    """Errors of one run on the knot grid (motor rad, m), from measured positions only."""

    theta_c: np.ndarray  # (M, n) commands that were sent
    e: np.ndarray  # (M, n) motor errors theta_d - theta_meas
    e_path: np.ndarray  # (M, 2) path-error components, m


def measure(frame: MotorFrame, rec: MeasuredRun) -> Measurement:
    if rec.fault is not None:
        raise ConfigError(f"lange: cannot learn from a faulted run ({rec.fault})")
    th_meas = frame.theta(rec.q_meas)
    e = frame.theta_d - th_meas
    p_meas = frame.cell.nominal.fk_positions(rec.q_meas[frame.knots])
    dp = frame.ref.tcp[frame.knots] - p_meas
    e_path = np.einsum("kal,ka->kl", frame._tangent_basis, dp)
    return Measurement(theta_c=frame.theta(rec.feedforward.q_c), e=e, e_path=e_path)


def score(frame: MotorFrame, rec: MeasuredRun, criterion: Criterion) -> float:
    """Measured criterion on the servo grid: joint criteria in mrad (rms over all joints, max
    over joints), path criteria in mm (nominal FK of the encoder positions)."""
    if rec.fault is not None:
        return float("inf")
    if criterion.endswith("joint"):
        e = (rec.q_d - rec.q_meas) * 1e3
        return float(np.sqrt(np.mean(e**2)) if criterion == "rms-joint" else np.max(np.abs(e)))
    p = frame.cell.nominal.fk_positions(rec.q_meas)
    d = rec.tcp_d - p
    t = rec.tangent
    e_p = d - np.einsum("ij,ij->i", d, t)[:, None] * t
    n = np.linalg.norm(e_p, axis=1) * 1e3
    return float(np.sqrt(np.mean(n**2)) if criterion == "rms-path" else np.max(n))


# --------------------------------------------------------------------------- identification
def excitation_signals(frame: MotorFrame, rng: np.random.Generator, std: float) -> np.ndarray:
    """White command noise at the knots (motor rad; joint std ``std``), start command kept."""
    ex = std * rng.standard_normal((frame.n_knots, len(frame.gear))) * frame.gear
    ex[0] = 0.0
    return ex


def identify_model(frame: MotorFrame, records: list[MeasuredRun], cfg: LangeConfig) -> ImpulseModel:
    """Eq. 1 from excitation runs, then ``sigma_0`` from data: the rms error with which the
    model predicts one run's errors from another's and the command difference (Section 2.2:
    "determined in advance by comparing real data and the predictions of the models")."""
    meas = [measure(frame, r) for r in records]
    runs = [(m.theta_c, frame.theta_d - m.e, frame.theta_d) for m in meas]
    model = identify(runs, n_g=cfg.n_g, lead=cfg.lead, bias_drift=cfg.bias_drift)
    res = []
    for a, b in zip(meas[:-1], meas[1:]):
        pred = a.e - model.predict_delta(b.theta_c - a.theta_c)
        res.append(pred - b.e)
    sigma = np.sqrt(np.mean(np.concatenate(res) ** 2, axis=0)) + 1e-9 * frame.gear
    return ImpulseModel(g=model.g, lead=model.lead, sigma=sigma)


# --------------------------------------------------------------------------- Eq. 2 / 8 / 9 / 11
def command_correction(
    frame: MotorFrame, model: ImpulseModel, m: Measurement, criterion: Criterion, cfg: LangeConfig
) -> np.ndarray:
    """Correction of the commands (M, n), motor rad, that the inverse KF estimates (Eq. 3:
    ``theta_c* = theta_c + dtheta``)."""
    rms_e = np.sqrt(np.mean(m.e**2, axis=0)) + 1e-12
    prior = InversePrior(step=cfg.step_factor * rms_e, smooth=cfg.smooth_factor * rms_e)
    M = frame.n_knots
    sigma0 = np.broadcast_to(model.sigma, m.e.shape)
    if criterion in ("rms-joint", "max-joint"):
        sig = sigma0.copy()
        if criterion == "max-joint":  # Eq. 8 per axis
            sig = max_error_sigma(m.e, model.sigma, cfg.alpha, cfg.e_min_ratio)
        return inverse_kf(model, m.e, sig, prior)
    if criterion not in CRITERIA:
        raise ConfigError(f"unknown lange criterion {criterion!r}; known: {', '.join(CRITERIA)}")
    # Eq. 11: sigma_p(k, l) = 1/w(l) sum_j |J_p(k, l, j)| sigma_0(j)
    w = np.asarray(cfg.w_path, float)
    sig = np.einsum("klj,j->kl", np.abs(frame.jac_path), model.sigma) / w
    if criterion == "max-path":  # Eq. 8 on the magnitude of the path error
        mag = np.linalg.norm(m.e_path, axis=1)
        sig = sig * max_error_sigma(mag, 1.0, cfg.alpha, cfg.e_min_ratio)[:, None]
    assert sig.shape == (M, 2)
    return inverse_kf(model, m.e_path, sig, prior, jac=frame.jac_path)


# --------------------------------------------------------------------------- Eq. 4 / 6
class FIRTrainer:
    """Features of Eq. 4 + Eq. 6 at the knots and their Kalman-filter training.

    The parameter layout is the ``fir`` parametrisation's: ``r_d(i, j)`` at
    ``j * n_d + i - 1``, then one block of ``n_c`` per coupling ``(j, j1)``.
    """

    def __init__(
        self, frame: MotorFrame, n_d: int, n_c: int, couplings: tuple[tuple[int, int], ...]
    ) -> None:
        self.frame, self.n_d, self.n_c, self.couplings = frame, n_d, n_c, couplings
        ref = frame.ref
        theta = ref.q @ frame.G.T
        N = ref.n_samples
        every = frame.cell.controller.ipo_every
        n_ahead = max(n_d, n_c if couplings else 0)
        k = frame.knots
        idx = np.minimum(k[None, :] + every * np.arange(1, n_ahead + 1)[:, None], N - 1)
        self.incr = theta[idx] - theta[k][None]  # (i, M, n) future increments, end held
        n = theta.shape[1]
        self.n_joints = n
        self.dim = n * n_d + len(couplings) * n_c

    def blocks(self, j: int) -> list[tuple[slice, np.ndarray]]:
        """Parameter slices of motor ``j`` (0-based) with their features (M, len)."""
        out = [(slice(j * self.n_d, (j + 1) * self.n_d), self.incr[: self.n_d, :, j].T)]
        off = self.n_joints * self.n_d
        for c, (jj, j1) in enumerate(self.couplings):
            if jj - 1 == j:
                out.append(
                    (
                        slice(off + c * self.n_c, off + (c + 1) * self.n_c),
                        self.incr[: self.n_c, :, j1 - 1].T,
                    )
                )
        return out

    def correction(self, params: np.ndarray) -> np.ndarray:
        """theta_c - theta_d at the knots (M, n) for FIR parameters."""
        out = np.zeros((self.frame.n_knots, self.n_joints))
        for j in range(self.n_joints):
            for sl, H in self.blocks(j):
                out[:, j] += H @ params[sl]
        return out

    def train(
        self, target: np.ndarray, params0: np.ndarray, sigma: np.ndarray, prior_std: float
    ) -> np.ndarray:
        """Recursive KF fit of the FIR weights to target corrections ``theta_c* - theta_d``
        (M, n), starting from ``params0`` with prior std ``prior_std``; ``sigma`` (n,) is the
        target noise (the inverse filter's sigma_0: the commands are only as good as the model)."""
        out = np.array(params0, float)
        for j in range(self.n_joints):
            bl = self.blocks(j)
            H = np.concatenate([h for _, h in bl], axis=1)
            x0 = np.concatenate([out[sl] for sl, _ in bl])
            kf = RecursiveKF(x0, np.full(len(x0), prior_std**2))
            kf.run(H, target[:, j], float(sigma[j]) ** 2)
            pos = 0
            for sl, _ in bl:
                n = sl.stop - sl.start
                out[sl] = kf.x[pos : pos + n]
                pos += n
        return out
