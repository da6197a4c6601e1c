"""FingertipIK: differential inverse kinematics from fingertip targets to finger joints.

Targets are the five fingertip sites' positions in the wrist frame (m), shape (5, 3), thumb
first. Each finger is its own kinematic chain (the wrist is a fixed mount), so the five
problems are independent; they are solved together, batched, as five small systems.

One iteration, per finger f with Jacobian ``J`` (3 x n_f), error ``e = target - tip`` and a
posture pull ``z = posture_gain * (q_relaxed - q)``:

    lambda = damping + error_damping * |e|^2       (Levenberg-Marquardt damping)
    dq     = z + J^T (J J^T + lambda I)^-1 (e - J z)
           = (J^T J + lambda I)^-1 (J^T e + lambda z)

the damped least-squares step with ``z`` projected on the task's (damped) null space; the
second form, using ``I - J^T (J J^T + lambda I)^-1 J = lambda (J^T J + lambda I)^-1``, is what
runs: one 21 x 21 solve for the whole hand (block diagonal, a block per finger).

Joint limits: a joint resting on a limit that the task pushes further out is pinned before
the solve (its Jacobian column dropped); a step that would still push a joint past its limit
fixes that joint at the limit and, in ``solve``, solves again without it (``limit_passes``
times), so the other joints of the chain take over instead of the chain stalling against the
limit (the usual failure of a clamped thumb). Jacobians are MuJoCo's site Jacobians
(``mj_jacSite``), tested against finite differences.

A step on an unreachable target moves toward the closest reachable point; ``solve`` returns
the best pose found with its residual, never NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hand_env.sim.hand import FINGERS, HandIndex

__all__ = ["COMMAND_ITERATIONS", "COMMAND_TOL", "FingertipIK", "IKConfig", "IKError", "IKResult"]

COMMAND_TOL = 1e-3  # (m) tolerance of a joint command solved for held fingertip targets
COMMAND_ITERATIONS = 60  # iterations per start of such a solve

_N_FINGERS = len(FINGERS)


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice when it is an increasing arithmetic sequence (a view then
    replaces a gather)."""
    if len(index) > 1:
        step = int(index[1] - index[0])
        if step > 0 and np.array_equal(index, index[0] + step * np.arange(len(index))):
            return slice(int(index[0]), int(index[-1]) + 1, step)
    return index


class IKError(ValueError):
    """Bad input to the IK: wrong shape, non-finite values, bad settings."""


@dataclass(frozen=True)
class IKConfig:
    """Settings of :class:`FingertipIK`.

    Attributes:
        damping: base damping of J J^T (m^2).
        error_damping: damping added per squared metre of a finger's error (unitless).
        posture_gain: fraction of the way to the relaxed posture pursued per iteration, in
            the null space of the fingertip task.
        max_step: largest change of one joint in one iteration (rad).
        limit_passes: re-solves per iteration after fixing joints at their limits.
        restarts: extra starting postures ``solve`` tries when it has not converged.
        stall_iterations, stall_tol: ``solve`` gives up a start (and goes on to the next)
            after ``stall_iterations`` iterations in a row that did not shrink the worst
            finger's error by ``stall_tol`` (m): out-of-reach targets stop costing the full
            ``max_iters`` per start.
    """

    damping: float = 1e-6  # (m^2)
    error_damping: float = 0.2
    posture_gain: float = 0.02
    max_step: float = 0.6  # (rad)
    limit_passes: int = 1
    restarts: int = 3
    stall_iterations: int = 5
    stall_tol: float = 1e-4  # (m)

    def __post_init__(self) -> None:
        for name in ("damping", "error_damping", "posture_gain", "max_step"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0 or (name == "max_step" and value == 0):
                raise IKError(f"IKConfig.{name} = {value!r}: expected a finite number >= 0")
        if self.posture_gain >= 1:
            raise IKError(f"IKConfig.posture_gain = {self.posture_gain!r}: expected < 1")
        if not (np.isfinite(self.stall_tol) and self.stall_tol >= 0):
            raise IKError(f"IKConfig.stall_tol = {self.stall_tol!r}: expected a distance >= 0 (m)")
        for name, least in (("limit_passes", 0), ("restarts", 0), ("stall_iterations", 1)):
            value = getattr(self, name)
            if not isinstance(value, int) or value < least:
                raise IKError(f"IKConfig.{name} = {value!r}: expected an integer >= {least}")


@dataclass(frozen=True)
class IKResult:
    """What :meth:`FingertipIK.solve` found.

    Attributes:
        qpos: (21,) finger joint angles (rad), in ``HandIndex.joint_names`` order.
        error: (5,) distance of each fingertip from its target (m), thumb first.
        iterations: iterations used, restarts included.
        converged: every fingertip within the tolerance.
    """

    qpos: np.ndarray
    error: np.ndarray
    iterations: int
    converged: bool


class FingertipIK:
    """Fingertip-position IK for the ToolGrasp hand in any model that contains it.

    Args:
        model: a compiled ``mujoco.MjModel`` holding the hand (the hand alone, its scene or a
            ToolGrasp world). The IK keeps its own ``MjData``; it never touches yours.
        config: solver settings.
    """

    def __init__(self, model: mujoco.MjModel, config: IKConfig | None = None) -> None:
        if not isinstance(model, mujoco.MjModel):
            raise IKError(
                f"FingertipIK takes a compiled mujoco.MjModel, got {type(model).__name__}; "
                "load one with hand_env.sim.hand.load_hand_model() or mujoco.MjModel.from_xml_path"
            )
        self.model = model
        self.config = config or IKConfig()
        self.hand = HandIndex(model)
        self._data = mujoco.MjData(model)
        mocap = self.hand.wrist_mocap_id
        self._data.mocap_pos[mocap] = 0.0  # wrist at the origin: world frame = wrist frame
        self._data.mocap_quat[mocap] = (1.0, 0.0, 0.0, 0.0)
        self.site_names: tuple[str, ...] = tuple(f"rh_{f}_tip" for f in FINGERS)
        self._sites = self.hand.fingertip_site_ids
        self._joints = self.hand.joint_ids
        self._qadr = self.hand.qpos_adr
        self.lower, self.upper = self.hand.joint_range.T.copy()
        self.relaxed = self.hand.relaxed_posture.copy()
        self._n = len(self._joints)
        self._finger_of_joint = self.hand.finger_of_joint
        self._dofs = self.hand.dof_adr
        self._dq = np.zeros(self._n)
        # track_unchecked's cache: the joint angles whose kinematics self._data holds (None
        # once anything else computed kinematics there) and their fingertips (5, 3)
        self._kinematics_at: np.ndarray | None = None
        self._tips_at = np.zeros((_N_FINGERS, 3))
        self._a = np.zeros((self._n, self._n))
        self._a_diag = np.einsum("ii->i", self._a)  # a writable view of the diagonal
        self._b = np.zeros(self._n)
        self._posture_target = self.config.posture_gain * self.relaxed
        # contiguous address ranges (the usual case) are indexed by slices, which cost less
        self._qadr_index = _as_slice(self._qadr)
        self._dof_index = _as_slice(self._dofs)
        self._site_index = _as_slice(self._sites)
        self._jac_full = np.zeros((3 * _N_FINGERS, model.nv))  # site Jacobians, all dofs
        self._jac_rows = [
            (self._jac_full[3 * f : 3 * f + 3], int(site)) for f, site in enumerate(self._sites)
        ]
        # deterministic restarts: mid-range, then seeded random in-limit postures
        rng = np.random.default_rng(12345)
        restarts = [(self.lower + self.upper) / 2]
        restarts += [rng.uniform(self.lower, self.upper) for _ in range(self.config.restarts)]
        self._restarts = restarts[: self.config.restarts]

    # -- kinematics -------------------------------------------------------------------------

    def _tips(self, q: np.ndarray) -> np.ndarray:
        """Fingertips (5, 3) at joint angles q (21,), possibly a view into the IK's own data
        (copy it to keep it); leaves the kinematics in self._data."""
        d = self._data
        self._kinematics_at = None
        d.qpos[self._qadr_index] = q
        mujoco.mj_kinematics(self.model, d)
        return d.site_xpos[self._site_index]

    def _jacobian(self) -> np.ndarray:
        """(15, 21) Jacobian of the fingertips (rows finger by finger, x y z) with respect to
        the finger joints, at the angles of the last :meth:`_tips` call."""
        m, d = self.model, self._data
        mujoco.mj_comPos(m, d)  # cdof, which mj_jac needs
        for view, site in self._jac_rows:
            mujoco.mj_jacSite(m, d, view, None, site)
        jac = self._jac_full[:, self._dof_index]
        if not jac.flags.c_contiguous:  # the mju_* routines need contiguous rows
            jac = np.ascontiguousarray(jac)
        return jac

    def _forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tips = self._tips(q)
        return tips, self._jacobian()

    def fingertips(self, qpos: np.ndarray) -> np.ndarray:
        """(5, 3) fingertip positions (m, wrist frame) for finger joint angles ``qpos``."""
        return self._tips(self._check_qpos(qpos)).copy()

    def jacobian(self, qpos: np.ndarray) -> np.ndarray:
        """(15, 21) d(fingertips)/d(qpos), rows finger by finger (x, y, z)."""
        return self._forward(self._check_qpos(qpos))[1]

    def workspace(self, samples: int = 4096, seed: int = 0, margin: float = 0.005) -> np.ndarray:
        """(5, 2, 3) per-finger box [low, high] (m, wrist frame) holding the fingertip over
        every corner of the joint ranges (each joint at a limit or mid-range) and ``samples``
        seeded random in-limit configurations, widened by ``margin``."""
        if samples < 1 or not np.isfinite(margin) or margin < 0:
            raise IKError(f"samples = {samples!r}, margin = {margin!r}: expected >= 1 and >= 0")
        rng = np.random.default_rng(seed)
        configs = list(rng.uniform(self.lower, self.upper, (samples, self._n)))
        # corners: finger by finger (fingers are independent), 3 levels per joint
        levels = np.stack([self.lower, (self.lower + self.upper) / 2, self.upper])  # (3, 21)
        longest = max(int(np.sum(self._finger_of_joint == f)) for f in range(_N_FINGERS))
        for code in range(3**longest):
            digits = [(code // 3**k) % 3 for k in range(longest)]
            q = self.relaxed.copy()
            for f in range(_N_FINGERS):
                for k, j in enumerate(np.flatnonzero(self._finger_of_joint == f)):
                    q[j] = levels[digits[k], j]
            configs.append(q)
        tips = np.array([self._tips(q).copy() for q in configs])
        return np.stack([tips.min(axis=0) - margin, tips.max(axis=0) + margin], axis=1)

    # -- checks ----------------------------------------------------------------------------

    @staticmethod
    def _check_targets(targets: np.ndarray) -> np.ndarray:
        t = np.asarray(targets, dtype=np.float64)
        if t.shape != (_N_FINGERS, 3):
            raise IKError(
                f"targets have shape {t.shape}: expected (5, 3) fingertip positions in the "
                "wrist frame (m), thumb first"
            )
        if not math.isfinite(float(t.sum())):  # cheap; a NaN or inf anywhere shows in the sum
            bad = sorted({FINGERS[i] for i in np.argwhere(~np.isfinite(t))[:, 0]})
            if bad:
                raise IKError(f"targets are not finite for {bad}")
        return t

    def _check_qpos(self, qpos: np.ndarray | None) -> np.ndarray:
        if qpos is None:
            return self.relaxed.copy()
        q = np.asarray(qpos, dtype=np.float64)
        if q.shape != self.lower.shape:
            raise IKError(
                f"qpos has shape {q.shape}: expected ({self.lower.size},) finger joint angles"
            )
        if not math.isfinite(float(q.sum())) and not np.all(np.isfinite(q)):
            raise IKError("qpos has non-finite values")
        return np.minimum(np.maximum(q, self.lower), self.upper)

    # -- one iteration -----------------------------------------------------------------------

    def _iterate(
        self, q: np.ndarray, targets: np.ndarray, tol: float = 0.0, passes: int | None = None
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """One damped least-squares iteration from q (21,); returns the new angles, each
        finger's squared error (m^2) at q and the largest of them. When every error is
        already within ``tol`` it returns q unchanged without computing a step. (Written for
        speed: MuJoCo's mju_* routines for the products and the Cholesky solve, numpy ufuncs
        with ``out=``.)"""
        err = targets - self._tips(q)  # (5, 3)
        err_sq = np.einsum("ij,ij->i", err, err)
        worst = float(err_sq.max())
        if worst <= tol * tol:
            return q, err_sq, worst
        jac = self._jacobian()  # (15, 21)
        return self._update(q, err, err_sq, jac, passes), err_sq, worst

    def _damped_system(
        self, q: np.ndarray, err: np.ndarray, err_sq: np.ndarray, jac: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The damped least-squares system of the step from q, ``J^T J + lambda I`` and ``J^T e
        + lambda z``, in the IK's buffers (valid until the next call), for fingertip errors
        err (5, 3), their squared norms err_sq and the (15, 21) contiguous Jacobian jac
        (modified in place). Joints resting on a limit that the task pushes further out are
        pinned up front (their columns dropped), so that the common case needs one solve."""
        c = self.config
        lam = err_sq.take(self._finger_of_joint)
        lam *= c.error_damping
        lam += c.damping  # (21,) per-joint damping, constant within a finger
        a, b = self._a, self._b
        mujoco.mju_mulMatTVec(b, jac, err.reshape(-1))  # J^T e, the descent direction
        # (masks, not a test and boolean indexing: fewer array operations, the same values)
        pinned = ((q <= self.lower) & (b < 0)) | ((q >= self.upper) & (b > 0))
        np.copyto(jac, 0.0, where=pinned)
        np.copyto(b, 0.0, where=pinned)
        mujoco.mju_mulMatTMat(a, jac, jac)  # J^T J, block diagonal (every entry written)
        self._a_diag += lam
        b += lam * (self._posture_target - c.posture_gain * q)  # + lambda z
        return a, b

    def _update(
        self,
        q: np.ndarray,
        err: np.ndarray,
        err_sq: np.ndarray,
        jac: np.ndarray,
        passes: int | None = None,
    ) -> np.ndarray:
        """The damped least-squares step from q for fingertip errors err (5, 3) (squared
        norms err_sq) with the (15, 21) contiguous Jacobian jac (modified in place), with
        ``passes`` limit re-solves (default ``config.limit_passes``); returns the new
        angles."""
        c = self.config
        a, b = self._damped_system(q, err, err_sq, jac)
        dq = self._dq
        passes = c.limit_passes if passes is None else passes
        for done in range(passes + 1):
            chol = a.copy()
            mujoco.mju_cholFactor(chol, 0.0)  # SPD: J^T J + lambda I, lambda > 0
            mujoco.mju_cholSolve(dq, chol, b)
            np.minimum(dq, c.max_step, out=dq)
            np.maximum(dq, -c.max_step, out=dq)
            q_new = q + dq
            q_in = np.minimum(np.maximum(q_new, self.lower), self.upper)
            blocked = q_in != q_new
            if not np.count_nonzero(blocked):
                return q_new
            if done == passes:  # no pass left to use what follows
                break
            # fix the blocked joints at their limits and solve again without them: a row of
            # the identity pins dq_j to (limit - q_j), its column moves to the right side
            fixed = np.flatnonzero(blocked)
            pinned = q_in[fixed] - q[fixed]
            b = b - a[:, fixed] @ pinned
            a = a.copy()
            a[fixed, :] = 0.0
            a[:, fixed] = 0.0
            a[fixed, fixed] = 1.0
            b[fixed] = pinned
        return q_in

    def track(self, targets: np.ndarray, qpos: np.ndarray, iterations: int = 1) -> np.ndarray:
        """Up to ``iterations`` warm-started iterations from ``qpos``, cheap enough for every
        control step; returns the new (21,) joint angles (rad), inside the joint limits.

        An iteration is kept only when it brings the fingertips closer to the targets (the
        root of the summed squared errors shrinks by at least ``config.stall_tol``); else
        ``qpos`` comes back as it is (clipped to the limits). A command tracking out-of-reach
        targets therefore stays where it is instead of wandering through the null space, and
        a target that moves by a fraction of a millimetre leaves it alone. Joints that would
        cross a limit are clamped there, and the next call pins them up front."""
        t = self._check_targets(targets)
        if not isinstance(iterations, int) or iterations < 1:
            raise IKError(f"iterations = {iterations!r}: expected a positive integer")
        q = self.track_unchecked(t, self._check_qpos(qpos), iterations)
        return q if q.flags.writeable else q.copy()

    def track_unchecked(self, targets: np.ndarray, qpos: np.ndarray, iterations: int) -> np.ndarray:
        """:meth:`track` for a caller that guarantees its inputs: ``targets`` a finite (5, 3)
        float64 array, ``qpos`` (21,) float64 inside the joint limits, ``iterations`` >= 1.
        Returns ``qpos`` itself (the same object) when no iteration was kept, else a new
        read-only array; called again with that array, it reuses the kinematics it has
        already computed there."""
        q = qpos
        if q is self._kinematics_at:  # the IK's data still hold q's kinematics
            err = targets - self._tips_at
        else:
            err = targets - self._tips(q)  # the kinematics at q stay in self._data
        err_sq = np.einsum("ij,ij->i", err, err)
        stall_tol = self.config.stall_tol
        for _ in range(iterations):
            q_next = self._track_update(q, err, err_sq, self._jacobian())
            tips_next = self._tips(q_next)
            err_next = targets - tips_next  # the next iteration's error, if kept
            err_sq_next = np.einsum("ij,ij->i", err_next, err_next)
            before = math.sqrt(float(np.add.reduce(err_sq)))  # = err_sq.sum(), cheaper
            after = math.sqrt(float(np.add.reduce(err_sq_next)))
            if after > before - stall_tol:
                break
            q, err, err_sq = q_next, err_next, err_sq_next
            q.flags.writeable = False  # so that the kinematics cached for it stay true
            self._kinematics_at, self._tips_at = q, tips_next.copy()
        return q

    def _track_update(
        self, q: np.ndarray, err: np.ndarray, err_sq: np.ndarray, jac: np.ndarray
    ) -> np.ndarray:
        """:meth:`_update` without limit passes (``passes=0``), in fewer array operations:
        the same arithmetic, so the same angles to the bit. Returns a new array."""
        c = self.config
        a, b = self._damped_system(q, err, err_sq, jac)
        mujoco.mju_cholFactor(a, 0.0)  # in place: a is rebuilt on the next call
        mujoco.mju_cholSolve(self._dq, a, b)
        dq = self._dq
        np.minimum(dq, c.max_step, out=dq)
        np.maximum(dq, -c.max_step, out=dq)
        q_new = np.add(q, dq)
        np.maximum(q_new, self.lower, out=q_new)
        return np.minimum(q_new, self.upper, out=q_new)

    def solve(
        self,
        targets: np.ndarray,
        qpos: np.ndarray | None = None,
        tol: float = 1e-3,
        max_iters: int = 100,
        restarts: int | None = None,
    ) -> IKResult:
        """Iterate until every fingertip is within ``tol`` (m) of its target.

        Starts from ``qpos`` (default: the relaxed posture); after ``max_iters`` iterations
        without convergence it restarts from up to ``restarts`` (default
        ``config.restarts``) other postures. Returns the best pose found (the smallest
        worst-finger error).
        """
        t = self._check_targets(targets)
        if not (np.isfinite(tol) and tol > 0):
            raise IKError(f"tol = {tol!r}: expected a positive distance (m)")
        if not isinstance(max_iters, int) or max_iters < 1:
            raise IKError(f"max_iters = {max_iters!r}: expected a positive integer")
        first = self._check_qpos(qpos)
        best_q, best_worst, best_err_sq, used = first, np.inf, np.full(_N_FINGERS, np.inf), 0
        tol_sq = tol * tol
        extra = self._restarts if restarts is None else self._restarts[: max(0, restarts)]
        stall_n, stall_tol = self.config.stall_iterations, self.config.stall_tol
        for start in [first, *extra]:
            q = start
            start_best, stalled = np.inf, 0  # (m) this start's smallest worst-finger error
            for _ in range(max_iters):
                q_next, err_sq, worst = self._iterate(q, t, tol)
                used += 1
                if worst < best_worst:
                    best_q, best_worst, best_err_sq = q, worst, err_sq
                if worst <= tol_sq:
                    return IKResult(q, np.sqrt(err_sq), used, True)
                q = q_next
                distance = float(np.sqrt(worst))
                if distance < start_best - stall_tol:
                    start_best, stalled = distance, 0
                else:
                    stalled += 1
                    if stalled >= stall_n:
                        break  # no progress: this start is done
            err = t - self._tips(q)
            err_sq = np.einsum("ij,ij->i", err, err)
            if err_sq.max() < best_worst:
                best_q, best_worst, best_err_sq = q, float(err_sq.max()), err_sq
            if best_worst <= tol_sq:
                return IKResult(best_q, np.sqrt(best_err_sq), used, True)
        return IKResult(best_q, np.sqrt(best_err_sq), used, False)

    def solve_command(self, targets: np.ndarray) -> IKResult:
        """The joint command for held fingertip targets: a full solve from the relaxed
        posture (``COMMAND_TOL``, ``COMMAND_ITERATIONS`` per start, the configured restarts).
        The env's fingertip mode commands this on an episode's first step and the planner's
        joint targets are this, so a plan's targets and its joint targets act alike."""
        return self.solve(targets, tol=COMMAND_TOL, max_iters=COMMAND_ITERATIONS)
