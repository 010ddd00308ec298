"""An invariant EKF on SE(2) reading what the EKF reads (`estimator: {type: iekf}`).

A. Barrau and S. Bonnabel, "The invariant extended Kalman filter as a stable observer", IEEE Trans.
Automatic Control 62(4), 2017 (B&B). The pose is X = [[R(theta), p], [0, 1]] in SE(2); the filter
keeps the EKF's mean (x, y, theta and the states after them) and machinery (`EkfEstimator`: rollback
for late fixes, gates, slip, consider states, errors in variables), and changes what its covariance
is the covariance of: the pose error is the left-invariant error

    eta = X^-1 X_hat = exp(xi),  xi = (rho_x, rho_y, phi)                                      (E1)

(rho the position error in the estimate's body frame, phi = theta_hat - theta), the states after the
pose keep their additive errors (Barrau's "imperfect IEKF" for states outside the group: A. Barrau,
"Non-linear state error based extended Kalman filters with applications to navigation", PhD thesis,
Mines ParisTech 2015). exp and log are SE(2)'s (`exp_se2`, `log_se2`):

    exp(rho, phi) = [[R(phi), V(phi) rho], [0, 1]],  V(phi) = [[s, -c], [c, s]],
    s = sin(phi) / phi, c = (1 - cos(phi)) / phi.                                             (E2)

Why left-invariant. The odometry moves the pose by an increment in its body frame, X' = X D(u)
(`D`: eqs 1-3's midpoint arc, u = (ds, dtheta)), and a fix observes the position in the world,
Y = X b + V with b = (0, 0, 1): B&B's left-invariant observation. With (E1) both are state-free:

    eta' = D(u)^-1 eta D(u_hat)  =>  xi' = Ad(D(u_hat)^-1) xi + B(u_hat) (u_hat - u),          (E3)
    X_hat^-1 Y - b = eta^-1 b - b + R(theta_hat)^T V  =>  z = R(theta_hat)^T (Y - p_hat),
                                                            H = [I_2, 0] on (rho, phi),        (E4)

Ad(T) = [[R, -J t], [0, 1]] for T = (R, t), J = [[0, -1], [1, 0]], and B = (D^-1 dD/du) the
body-frame derivative of the increment. The error's propagation (E3) is exact in xi, whatever the
estimate (B&B's log-linear property): the pose block of F depends on the reading alone, where the
EKF's depends on theta_hat. The right-invariant (world-frame) error eta = X_hat X^-1 would make a
world-frame fix's Jacobian [I_2, J p_hat], state-dependent (it suits observations in the body frame,
Y = X^-1 b), and the body-frame inputs' noise and calibration errors enter it through Ad(X_hat):
left it is.

The calibration states (gyro bias, wheel scales, track factor, count errors) enter through u (E3's
B (u_hat - u), with u's Jacobians from `runner.estimation.ekf_models`), so F's columns for them
depend on the reading and the calibration estimates but not on the pose: the "imperfect" part.
Everything is written as the EKF's Jacobians in the chart xi -> X_hat exp(xi), whose Jacobian at
xi = 0 is T(theta_hat) = diag(R(theta_hat), 1, I): F = T'^-1 F_ekf T, G = T'^-1 G_ekf (chain rule; a
test checks the pose block is Ad(D^-1) and every block finite differences of (E3)). The fix's noise
R(theta_hat)^T R R(theta_hat) is R: the fixes' noise is isotropic. The gyro measures Euclidean states
(yaw_rate + bias): its update is the EKF's.

Update (B&B's IEKF): K from P and (E4), Joseph form; the pose moves along the group,
X_hat+ = X_hat exp(dx) with dx = K z (`_correct`), the other states by addition. P is then carried
to the chart of X_hat+: about X_hat the posterior error is N(-dx, P+), and exp(-dx + e) exp(dx) =
exp(J_r(dx) e) to first order (`right_jacobian`), so

    P+ <- J P+ J^T,  J = diag(J_r(dx), I)                                                      (E5)

(the covariance reset: F. G. Maurer et al., "Equivalence of left- and right-invariant extended
Kalman filters on matrix Lie groups", arXiv 2506.01514, 2025). Without it a heading correction dphi
turns the position covariance by all of dphi where the truth's turns by about half: at 64 ticks per
revolution a gyro update corrects the heading by up to 0.17 rad, and the harsh case had 90.8 % of
ticks inside the NEES bounds (96.4 % with it, the EKF 97.6 %). The errors-in-variables correction
(`EkfEstimator._debias`, a few 1e-4) is applied along exp without a reset.

What differs from the EKF. To first order the propagation is the EKF's in other coordinates (the
EKF's F at theta_hat is T' Ad(D^-1) T^-1; its fix Jacobian is constant too, so there is no false
observability for the IEKF to remove, as there is in EKF SLAM). What differs is the belief: a
Gaussian on xi, updated linearly in the body frame and reset to the corrected estimate, whose
second moment in (x, y, theta) about X_hat, the covariance the NEES is taken against, is that of
X = X_hat exp(-xi), xi ~ N(0, P) (`pose_second_moment`): a banana when the heading is uncertain,
not the tangent ellipse. README and docs/explanation/ekf.md give what that gains, measured.
"""

from __future__ import annotations

import math

import numpy as np

from runner.core.geometry import wrap_angle
from runner.estimation import ekf_models as models
from runner.estimation.ekf import EkfEstimator, _Measurement, _Reading

J = np.array([[0.0, -1.0], [1.0, 0.0]])
#: Gauss-Hermite nodes and weights (probabilists', weights summing to 1) for the heading error's
#: Gaussian in `pose_second_moment`: exact for polynomials of degree < 80 in phi.
_NODES, _WEIGHTS = np.polynomial.hermite_e.hermegauss(40)
_WEIGHTS = _WEIGHTS / math.sqrt(2.0 * math.pi)


def rotation(phi: float) -> np.ndarray:
    """R(phi), (2, 2)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _v_matrix(phi: float) -> np.ndarray:
    """V(phi) of (E2), (2, 2); its series near phi = 0."""
    if abs(phi) < 1e-6:
        s, c = 1.0 - phi * phi / 6.0, 0.5 * phi
    else:
        s, c = math.sin(phi) / phi, (1.0 - math.cos(phi)) / phi
    return np.array([[s, -c], [c, s]])


def exp_se2(xi: np.ndarray) -> np.ndarray:
    """(E2): the pose (3, 3) of the twist xi = (rho_x, rho_y, phi)."""
    T = np.eye(3)
    T[:2, :2] = rotation(float(xi[2]))
    T[:2, 2] = _v_matrix(float(xi[2])) @ np.asarray(xi[:2], dtype=float)
    return T


def log_se2(T: np.ndarray) -> np.ndarray:
    """The inverse of `exp_se2` for |phi| < pi: the twist (3,) of the pose T (3, 3)."""
    phi = math.atan2(T[1, 0], T[0, 0])
    return np.array([*np.linalg.solve(_v_matrix(phi), T[:2, 2]), phi])


def adjoint(T: np.ndarray) -> np.ndarray:
    """Ad(T) (3, 3) on twists (rho, phi): T exp(xi) T^-1 = exp(Ad(T) xi)."""
    A = np.eye(3)
    A[:2, :2] = T[:2, :2]
    A[:2, 2] = -J @ T[:2, 2]
    return A


def right_jacobian(xi: np.ndarray) -> np.ndarray:
    """J_r(xi) (3, 3): exp(xi + e) = exp(xi) exp(J_r(xi) e) to first order in e (Sola, Deray and
    Atchuthan, "A micro Lie theory for state estimation in robotics", 2018, eq. 164); near phi = 0,
    I - ad(xi) / 2."""
    r1, r2, phi = (float(v) for v in xi)
    if abs(phi) < 1e-6:
        return np.array([[1.0, 0.5 * phi, -0.5 * r2], [-0.5 * phi, 1.0, 0.5 * r1], [0.0, 0.0, 1.0]])
    s, c = math.sin(phi), math.cos(phi)
    return np.array(
        [
            [s / phi, (1.0 - c) / phi, (phi * r1 - r2 + r2 * c - r1 * s) / phi**2],
            [(c - 1.0) / phi, s / phi, (r1 + phi * r2 - r1 * c - r2 * s) / phi**2],
            [0.0, 0.0, 1.0],
        ]
    )


def pose_matrix(x: float, y: float, theta: float) -> np.ndarray:
    """The pose (3, 3) of (x, y, theta)."""
    T = np.eye(3)
    T[:2, :2] = rotation(theta)
    T[:2, 2] = x, y
    return T


def chart_jacobian(theta: float, size: int) -> np.ndarray:
    """T(theta) (size, size): d(x, y, theta, ...) / d(xi, ...) at xi = 0 for X_hat exp(xi)."""
    T = np.eye(size)
    T[:2, :2] = rotation(theta)
    return T


def invariant_jacobians(
    x: np.ndarray,
    layout: models.StateLayout,
    d_left: float,
    d_right: float,
    dt: float,
    track_width: float,
    rate: models.RateWindow | None = None,
    closes: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`models.motion_jacobians` (same arguments and outputs) for the invariant error (E1, E3):
    F = T'^-1 F_ekf T, G = T'^-1 G_ekf, g = T'^-1 g_ekf, T at the prior heading, T' at the predicted."""
    F, G, g = models.motion_jacobians(x, layout, d_left, d_right, dt, track_width, rate, closes)
    after = models.propagate(x, layout, d_left, d_right, dt, track_width, rate, closes)
    F, G, g = _in_chart(F, G, g, theta=float(x[models.THETA, 0]), theta_after=float(after[models.THETA, 0]))
    return F, G, g


def _in_chart(*jacobians: np.ndarray, theta: float, theta_after: float) -> tuple[np.ndarray, ...]:
    """The EKF's motion Jacobians (F first, then any of G, g) in the invariant charts: rows by
    T(theta_after)^-1, F's columns by T(theta) (`invariant_jacobians`). Changed in place."""
    back = rotation(theta_after).T
    for M in jacobians:
        M[:2] = back @ M[:2]
    F = jacobians[0]
    F[:, :2] = F[:, :2] @ rotation(theta)
    return jacobians


def pose_second_moment(theta: float, P: np.ndarray) -> np.ndarray:
    """E[e e^T] (3, 3) for e = (x_hat - x, y_hat - y, wrap(theta_hat - theta)) when X = X_hat exp(-xi),
    xi ~ N(0, P) (P the pose block, (3, 3)): the covariance in (x, y, theta) the NEES is taken against.

    X_hat exp(-xi) puts p_hat - p = R(theta_hat) V(-phi) rho (E2). Given phi, rho is Gaussian with mean
    k phi (k = P_rho,phi / P_phi,phi) and covariance C (the Schur complement), so the moment is exact
    given phi, and phi's Gaussian is integrated by Gauss-Hermite quadrature.
    """
    var_phi = float(P[2, 2])
    cross = P[:2, 2]
    k = cross / var_phi
    C = P[:2, :2] - np.outer(cross, cross) / var_phi
    R = rotation(theta)
    M = np.zeros((3, 3))
    for node, w in zip(_NODES, _WEIGHTS, strict=True):
        phi = math.sqrt(var_phi) * float(node)
        A = R @ _v_matrix(-phi)
        mean = k * phi
        M[:2, :2] += w * (A @ (C + np.outer(mean, mean)) @ A.T)
        M[:2, 2] += w * (A @ mean) * wrap_angle(phi)
        M[2, 2] += w * wrap_angle(phi) ** 2
    M[2, :2] = M[:2, 2]
    return M


class InvariantEkf(EkfEstimator):
    """`EkfEstimator` with the left-invariant pose error (see the module docstring): same arguments,
    same state vector and calls; `covariance` is P in the state's own coordinates (to first order),
    `pose_covariance` the belief's second moment in (x, y, theta)."""

    motion_jacobians = staticmethod(invariant_jacobians)

    def fix_residual(self, z: np.ndarray, hz: np.ndarray) -> np.ndarray:
        """(E4): the innovation z - h(x) turned into the estimate's body frame (heading wrapped)."""
        y = models.fix_residual(z, hz)
        y[:2] = rotation(float(self._kf.x[models.THETA, 0])).T @ y[:2]
        return y

    def _jacobian(self, reading: _Reading, u: list[float]) -> np.ndarray:
        """F with the reading replaced by u (the errors-in-variables terms differentiate it in u), in
        the charts of the reading's own prediction: the applied correction is X_hat' exp(K y), and
        X_hat' moves with the noise as T' does, so the bias to remove is the EKF's, T'^-1 E[K_ekf y];
        differentiating T' too would add a spurious term."""
        x, layout, rate = self._kf.x, self.layout, self._rate_window(reading)
        track_width, closes = self._kf.track_width, reading.closes
        F = models.motion_jacobians(x, layout, u[0], u[1], u[2], track_width, rate, closes)[0]
        dt = reading.t1 - reading.t0
        after = models.propagate(x, layout, reading.d_left, reading.d_right, dt, track_width, rate, closes)
        return _in_chart(F, theta=float(x[models.THETA, 0]), theta_after=float(after[models.THETA, 0]))[0]

    def _update(self, m: _Measurement) -> None:
        """Every update with its gain and the Joseph form, so that `_correct` moves the pose; then
        P is carried to the chart of X_hat+ (`right_jacobian`, E5)."""
        before = self._kf.x[:3, 0].copy()
        self._consider_update(m)
        step = log_se2(np.linalg.inv(pose_matrix(*before)) @ pose_matrix(*self._kf.x[:3, 0]))
        reset = np.eye(self.layout.size)
        reset[:3, :3] = right_jacobian(step)
        self._kf.P = reset @ self._kf.P @ reset.T

    def _correct(self, dx: np.ndarray) -> None:
        """X_hat exp(dx_pose) for the pose (B&B's IEKF update), addition for the other states."""
        x = self._kf.x
        theta = float(x[models.THETA, 0])
        out = x + dx
        out[:2, 0] = x[:2, 0] + rotation(theta) @ _v_matrix(float(dx[2, 0])) @ dx[:2, 0]
        self._kf.x = out

    @property
    def covariance(self) -> np.ndarray:
        """The covariance of (x, y, theta, ...) to first order: T P T^T (see `chart_jacobian`)."""
        T = chart_jacobian(float(self._kf.x[models.THETA, 0]), self.layout.size)
        return T @ self._kf.P @ T.T

    @property
    def pose_covariance(self) -> np.ndarray:
        """The belief's second moment (3, 3) in (x, y, theta) about the estimate (`pose_second_moment`)."""
        return pose_second_moment(float(self._kf.x[models.THETA, 0]), self._kf.P[:3, :3])
