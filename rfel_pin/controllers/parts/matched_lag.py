"""The matched lag: (10)'s errors compare the state with the desired point as late as it is seen."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._validation import FloatArray
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class MatchedLag(Part):
    """On a declared loop with a measurement delay ``tau_m`` and a velocity lag ``tau_v``
    [s] (``ctrl.loop``, docs/math.md §10.1), the errors of (10) compare the measured state
    with the desired point as late as the measurement sees it, to first order::

        e     = (q_d (+) (-tau_m v_d)) (-) q          ~ q_d(t - tau_m) (-) q
        e_dot = (v_d - (tau_m + tau_v) a_d) - v       ~ v_d(t - tau_m - tau_v) - v

    The model's feedforward stays on the desired point itself.  A velocity estimate that lags
    by ``tau_v`` reads ``v(t - tau_v) ~ v - tau_v a``; compared with ``v_d(t)`` it puts the
    bias ``tau_v a_d`` into ``s``, and the learning drives that biased ``s`` to zero: the
    arm then tracks with an error of about ``tau_v |a_d| / lambda`` however well the model has
    learnt.  Compared with the desired point as late as the measurement, the bias is gone to
    first order.  A loop that is only assumed (no ``loop=``, ``ctrl.loop_declared`` false)
    is not matched: matching a lag the loop does not have would put the same bias in with
    the other sign.

    Proof: on the exact loop nothing changes.  Theorem 1 assumes an exact state; with a lagged
    one, the errors here are the true errors of ``t - tau`` up to ``O(tau^2 |jerk|)``, a
    bounded modelling error of the form (14) that ``rho_hat`` covers: ultimately bounded in a
    set of that size instead of one of size ``O(tau |a_d|)``.  Off: leave it out.
    """

    def reference(
        self, ctrl: RobustFEL, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        loop = ctrl.loop
        if not ctrl.loop_declared or (loop.measurement_delay == 0 and loop.velocity_lag == 0):
            return q_d, v_d
        tau_m = loop.measurement_delay  # [s]
        q_seen = ctrl.robot.integrate(q_d, -tau_m * v_d) if tau_m else q_d  # (nq,)
        v_seen = v_d - (tau_m + loop.velocity_lag) * a_d  # (nv,) [rad/s]
        return q_seen, v_seen
