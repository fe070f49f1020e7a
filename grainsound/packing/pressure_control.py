"""The packing protocol's barostat: the next affine box strain from the measured stress."""

from __future__ import annotations

import numpy as np

__all__ = ["PressureController"]


class PressureController:
    """Choose the next affine box strain from the measured diagonal stress.

    The mean pressure P = mean(σ_ii) is driven to the target along the log volume
    s = Σ_a ln L_a by a bracketed secant (regula falsi with the Illinois fix): near
    jamming P(s) is almost linear in φ but jumps at rearrangements and is zero when
    the packing unjams, so the bracket keeps the search from running away.  The
    deviatoric part σ_ii − P is removed by volume-preserving strains with a shear
    modulus estimated from the previous response.

    Parameters
    ----------
    target : float
        P̂ target.
    dimension : int
    bulk_guess : float
        First estimate of the bulk modulus −dP/ds (κ/d^(D-2)); a harmonic packing
        near jamming has B ≈ 0.25–0.5.
    max_step : float
        Largest change of s per cycle.
    """

    def __init__(self, target: float, dimension: int, bulk_guess: float = 0.3, max_step: float = 0.05):
        self.target = target
        self.dim = dimension
        self.bulk = bulk_guess
        self.shear = bulk_guess / 4.0
        self.max_step = max_step
        self.above = None  # (s, P) with P > target and the largest s seen
        self.below = None  # (s, P) with P < target and the smallest s seen
        self._side = 0     # Illinois: which end was kept twice
        self._last = None  # (e, deviatoric stress, deviatoric step) of the previous cycle
        self._prev_point = None  # (s, P) of the previous cycle

    def propose(self, log_lengths: np.ndarray, sigma_diag: np.ndarray) -> np.ndarray:
        """Log-strain step per axis (add to ln L_a) for the next cycle."""
        e = np.asarray(log_lengths, float)
        sigma = np.asarray(sigma_diag, float)
        s, pressure = float(e.sum()), float(sigma.mean())
        pt = self.target
        if self._prev_point is not None:
            s_prev, p_prev = self._prev_point
            if abs(s - s_prev) > 0 and pressure > 0 and p_prev > 0:
                slope = (p_prev - pressure) / (s - s_prev)
                if slope > 0:  # a local secant; a rearrangement can make it negative, then keep the old
                    self.bulk = float(np.clip(slope, 0.02, 5.0))
        self._prev_point = (s, pressure)
        if pressure > pt:
            if self.above is None or s >= self.above[0]:
                self.above = (s, pressure)
                if self._side == 1 and self.below is not None:
                    self.below = (self.below[0], 0.5 * (self.below[1] + pt))
                self._side = 1
        else:
            if self.below is None or s <= self.below[0]:
                self.below = (s, pressure)
                if self._side == -1 and self.above is not None:
                    self.above = (self.above[0], 0.5 * (self.above[1] + pt))
                self._side = -1
        if self.above is not None and self.below is not None and self.below[0] > self.above[0]:
            (s_a, p_a), (s_b, p_b) = self.above, self.below
            new_s = s_a + (pt - p_a) * (s_b - s_a) / (p_b - p_a)
            lo, hi = s_a, s_b
            if not lo < new_s < hi:
                new_s = 0.5 * (lo + hi)
            ds = new_s - s
            newton = (pressure - pt) / self.bulk
            if abs(ds) < 0.25 * abs(newton):
                # A rearrangement moved P(s): the far end of the bracket is stale.  Drop it
                # and take the Newton step instead of creeping towards a point that is gone.
                if pressure > pt:
                    self.below = None
                else:
                    self.above = None
                self._side = 0
                ds = newton
        else:
            # no bracket yet: a Newton step with the modulus guess (unjammed: compress)
            ds = (pressure - pt) / self.bulk if pressure > 0 else -pt / self.bulk
            ds = float(np.clip(ds, -self.max_step, self.max_step))
        ds = float(np.clip(ds, -self.max_step, self.max_step))

        deviatoric = (sigma - pressure) if pressure > 0 else np.zeros(self.dim)
        if self._last is not None:
            _, dev_prev, de_prev = self._last
            norm = float(np.dot(de_prev, de_prev))
            if norm > 0:
                estimate = -float(np.dot(deviatoric - dev_prev, de_prev)) / (2.0 * norm)
                # No response (or a rearrangement against the step): try a bolder step next.
                self.shear = estimate if estimate > 0 else 0.5 * self.shear
                self.shear = float(np.clip(self.shear, 1e-5, self.bulk))
        de_dev = deviatoric / (2.0 * self.shear)  # more stress along a: lengthen it
        de_dev -= de_dev.mean()
        biggest = np.abs(de_dev).max()
        if biggest > 0.2 * self.max_step:
            de_dev *= 0.2 * self.max_step / biggest
        self._last = (e, deviatoric, de_dev)
        return ds / self.dim + de_dev
