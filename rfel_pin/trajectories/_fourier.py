"""Vector-valued truncated Fourier series of a phase, fitted to samples on a periodic grid."""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray


class FourierSeries:
    """``f(theta) = a0 + d theta + sum_h (A_h cos h theta + B_h sin h theta)``, ``h = 1 .. H``.

    The drift ``d`` lets an angle that turns by whole revolutions per period (a continuous
    joint) be represented; it is zero otherwise.

    Args:
        a0: mean value, shape ``(n,)``.
        cos_coeffs: ``A``, shape ``(n, H)``.
        sin_coeffs: ``B``, shape ``(n, H)``.
        drift: ``d``, shape ``(n,)``, per radian of ``theta``.
    """

    def __init__(
        self, a0: FloatArray, cos_coeffs: FloatArray, sin_coeffs: FloatArray, drift: FloatArray
    ) -> None:
        self.a0 = a0
        self.cos_coeffs = cos_coeffs
        self.sin_coeffs = sin_coeffs
        self.drift = drift
        self.orders = np.arange(1, cos_coeffs.shape[1] + 1, dtype=float)

    @property
    def harmonics(self) -> int:
        """Number of harmonics ``H`` kept."""
        return int(self.cos_coeffs.shape[1])

    @classmethod
    def fit(cls, samples: FloatArray, tol: float, drift: FloatArray) -> tuple[FourierSeries, bool]:
        """Trigonometric interpolation of ``samples[k] = f(2 pi k / N)``, truncated.

        ``drift`` is the known ``d`` (``f(theta + 2 pi) = f(theta) + 2 pi d``), removed before
        the fit.

        The harmonics beyond ``H`` are dropped, ``H`` being the smallest order whose tail (the
        sum of the largest coefficient magnitude of each dropped harmonic) is below ``tol``;
        this also filters the round-off of the samples out of the derivatives.

        Returns:
            The series and whether the tail fell below ``tol`` before the grid's Nyquist
            order (``False`` means the grid is too coarse for the signal).
        """
        n_points = samples.shape[0]
        phases = 2.0 * np.pi * np.arange(n_points) / n_points
        spectrum = np.fft.rfft(samples - np.outer(phases, drift), axis=0) / n_points
        top = (n_points - 1) // 2  # the Nyquist term of an even grid is not kept
        a = 2.0 * spectrum[1 : top + 1].real.T
        b = -2.0 * spectrum[1 : top + 1].imag.T
        magnitude = np.hypot(a, b).max(axis=0)
        tail = np.cumsum(magnitude[::-1])[::-1]  # tail[h] = sum of orders h+1 .. top
        below = np.flatnonzero(tail <= tol)
        resolved = below.size > 0 and below[0] < top - 2
        keep = int(below[0]) if below.size else top
        series = cls(spectrum[0].real.copy(), a[:, :keep].copy(), b[:, :keep].copy(), drift)
        return series, resolved

    def evaluate(self, theta: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Values and first two ``theta``-derivatives at the phases ``theta`` (shape ``(m,)``).

        Returns:
            Three arrays of shape ``(m, n)``.
        """
        ang = np.outer(self.orders, theta)
        c, s = np.cos(ang), np.sin(ang)
        a, b, h = self.cos_coeffs, self.sin_coeffs, self.orders
        value = self.a0[:, None] + np.outer(self.drift, theta) + a @ c + b @ s
        first = self.drift[:, None] + (b * h) @ c - (a * h) @ s
        second = -((a * h**2) @ c + (b * h**2) @ s)
        return value.T, first.T, second.T

    def time_matrix(self, omega: float) -> FloatArray:
        """``K`` with ``K @ [cos(h w t); sin(h w t)] = [f - a0 - d w t; df/dt - d w; d2f/dt2]``.

        Shape ``(3 n, 2 H)`` for the angular frequency ``omega`` [rad/s] of ``theta = w t``.
        """
        a, b = self.cos_coeffs, self.sin_coeffs
        hw = self.orders * omega
        return np.vstack(
            (
                np.hstack((a, b)),
                np.hstack((b * hw, -a * hw)),
                np.hstack((-a * hw**2, -b * hw**2)),
            )
        )
