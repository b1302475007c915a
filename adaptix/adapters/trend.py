"""``trend-spsa``: ``tracking-spsa`` that tells a drifting optimum from one that stands
still, follows the drift with a velocity estimate, probes wider in more dimensions, and
searches off a plateau.

Everything of ``tracking-spsa`` (adaptix/adapters/tracking.py: normalised differences
``z = clip(d / s, +-z_max)``, Hadamard rounds, Rprop trust radii, the acceptance test,
settling, the change detector) is kept. Added, in the order one iteration runs them:

* **probe floor per dimension**: the smallest perturbation is ``c_min (N / 2)^0.6`` for
  N > 2 parameters (``c_min`` for N <= 2). The difference d mixes the slopes of all N
  parameters, so in a rotated valley each direction's share of it shrinks as N grows;
  a wider floor keeps the valley's soft directions above the noise (``valley-4``,
  ``valley-8``: docs/adapters.md).
* **trend test** (a watch): per parameter, exponential averages (rate ``trend_rate`` = r)
  of ``u_i = z Delta_i`` and of ``z^2``. With no slope each average m_i has mean 0 and
  variance ``r / (2 - r) E[z^2]``, so ``T = sum_i m_i^2 / (r / (2 - r) mean z^2)`` is about
  chi-square with N degrees of freedom; ``T > N + trend_threshold sqrt(2 N)`` says the
  gradient estimate has stayed significant. That is true during a first descent as much as
  under a drift, so it only starts a *watch* of ``watch_iterations``: settling is suspended
  (the probes stay at their floor, so the tests keep their power) and nothing else changes.
* **velocity test** (drift): exponential averages (rate ``velocity_test_rate`` = b) of each
  SPSA step of the centre, ``p_i``, and of ``mean_i p_i^2``. ``V = sum_i pbar_i^2 (2 - b) /
  (b mean p^2)`` is the same kind of statistic for the centre's path: small while a slope
  holds the centre about a fixed point (each step partly undoes the last), larger while it
  keeps moving one way (for independent steps, as on a flat cost, V is about chi-square with
  N degrees of freedom: mean N, standard deviation sqrt(2 N)). ``V > N + velocity_threshold
  sqrt(2 N)`` starts *drift mode* for ``watch_iterations``, but only within ``watch_iterations``
  of a *strong* trend test, ``T > N + drift_threshold sqrt(2 N)``, or of an alarm of the change
  detector that it takes as a changed plant (a jump). While it may start, once the running level
  has stopped falling for ``drift_quiet`` iterations, every perturbation is at least
  ``start_perturbation``: the cost difference a slope makes grows with the probe, so 0.025
  against the floor's 0.01 (N <= 2) measures the lag's slope with 2.5 times the
  signal-to-noise, and the centre keeps up with a drift before drift mode is on (on a cost that
  does not depend on the parameters the probes' width changes no number the tests see: no
  false start more). Once on, drift mode is renewed by ``V > velocity_renew N`` (hysteresis:
  under the suite's drifts V hovers about N, and a lapse costs the drift's lag), V then
  averaging the centre's whole motion per iteration, its SPSA step plus the fed-forward
  velocity (``renew_on_motion``: under a drift the velocity carries about half of the motion,
  and the steps alone let drift mode lapse), and by a significant trend test. The two
  statistics are nearly one (each step is the radius times the clipped u_i), so the velocity
  test alone cannot keep the
  trend test's false alarms out: with the start gated by a trend test at 3 standard deviations
  (the third version) a cost that does not depend on the parameters started drift mode in 4
  runs of 10, with 6 standard deviations in 4 runs of 100 (the fourth version; this one, whose
  velocity test starts at half a standard deviation, in 5.5: docs/adapters.md). The price: a
  slow drift, whose gradient the centre's steps keep small, is found later (mostly by a jump).
* **in drift mode**: the trust radii are kept in ``[drift_radius_min, drift_radius_max]``
  (Rprop and settling, built for an optimum that stands still, would shrink them under the
  drift's sign flips, and the lag would grow); the centre is advanced each iteration by
  ``v``, an exponential average (rate ``velocity_rate``) of its SPSA steps (under a constant
  drift v carries half of the centre's motion, halving the lag the steps need); once the
  running level has not fallen for ``drift_quiet`` iterations (the drift, not a descent,
  is what the centre follows), every perturbation is at least ``drift_perturbation``.
* **no return under a drift**: while in drift mode, or within ``return_memory`` iterations of
  a significant trend test, an alarm of the change detector is a changed plant (the radii
  widen) and never a return to the best centre: under a drift the best centre is stale.
* **clip**: ``z_max`` = 1.5 (``tracking-spsa``: 2.5), a Huber-like bound on how far one
  pair of blocks can move the centre, so that one outlier block (a stumble) moves it
  at most 1.5 radii.
* **robust scale and level** (``outlier_bound`` = k = 2.5): after ``warmup``, d^2 enters the
  scale's average winsorised at (k s)^2, so one outlier block widens s at most
  sqrt(1 + scale_rate (k^2 - 1)) = 1.23-fold (unclipped, one stumble of 20 noise scales widened
  it 6-fold and froze the steps for tens of iterations: z = d / s small); and a pair whose
  blocks differ by more than k s is judged, by the change detector, the acceptance test and
  settling, at its lower block plus k s / 2 (the higher one is taken for the outlier: a stumble
  raises the cost), so that one block does not read as a changed plant. A changed plant
  raises both blocks of a pair and is still seen.

* **the plateau search** (the sixth version): within ``explore_window`` iterations of the start, while the
  running level has fallen at most ``explore_progress`` times (a descent makes progress every few
  iterations), no trend test is significant (T < N) and nothing has been found for ``explore_start``
  iterations, the search widens every trust radius by ``explore_grow`` per iteration (up to ``rho_max``).
  It is judged in a robust scale of the noise, ``median |d| / 0.6745`` over the last ``explore_start``
  differences (sqrt(2) sigma on a flat cost, as s is; heavy tails widen s, not the median): the running
  level ``explore_gain`` such scales below the search's start ends it, found (the radii stay wide, Rprop
  narrows them in the descent); a CUSUM of the pair means above that start (slack ``explore_slack``,
  threshold ``explore_threshold``) or ``explore_iterations`` without a find undo it (the centre and radii
  as they were; the next wait doubles). On a flat cost sign-flipping steps shrink the radii to their floor,
  right where the optimum stands and the slope is below the noise, wrong where the cost is flat over a region
  wider than the probes (``landscape-plateau``, UPed's final model above 3.25e5 Pa). After the window a
  search starts only with ``explore_after`` > 0: measured, a later search at a minimum reached by a descent
  costs more than it finds (docs/adapters.md).
* **walls** (the sixth version): within ``wall_memory`` iterations of a pair whose blocks differed beyond
  ``outlier_bound`` scales (one probe over a wall: an optimum beside a cliff, UPed's at 140 deg/s), an
  alarm is a wall first, answered by a return, even under a drift or ``return_memory``; one soon after that
  return is a changed plant, as without a drift. A drift or a jump of the plant raises both blocks of a pair
  (``wall_memory`` = 0 restores the fifth version). And the best centre a return goes to is the centre's
  exponential average at the rate of the running level (``return_to_average``): the level lags the centre
  by about 1 / rate iterations, so the centre when the level was lowest had already walked on, on an
  optimum beside a cliff over its edge.

Every quantity is in units of the difference scale s or of the unit box, so an affine
change of the cost (a x cost + b, a > 0) or of the parameters' units changes no proposal.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping
from typing import Any

from pydantic import Field, model_validator

from ..parameters import ParameterSpace
from .common import options_model
from .tracking import TrackingOptions, TrackingSPSA


#: The probe floor is c_min (N / 2)^this for N > 2 parameters (measured on valley-4 and valley-8,
#: docs/adapters.md: 0.5 left valley-4's steady state 1 point above cma's, 0.6 does not).
DIMENSION_EXPONENT = 0.6


class TrendOptions(TrackingOptions):
    """``TrackingOptions`` with the tests' and drift mode's; the defaults are the one set measured
    in docs/adapters.md."""

    z_max: float = Field(default=1.5, gt=0, description="clip of the normalised difference")
    trend_rate: float = Field(default=0.05, gt=0, lt=1, description="rate of the averages of u_i and z^2")
    trend_threshold: float = Field(default=3.0, gt=0, description="the trend test fires above N + this x sqrt(2 N)")
    watch_iterations: int = Field(default=40, ge=1, description="iterations a watch and drift mode last after "
                                  "their last renewal")
    velocity_test_rate: float = Field(default=0.05, gt=0, lt=1, description="rate of the velocity test's averages "
                                      "of the centre's steps")
    velocity_threshold: float = Field(default=0.5, gt=0, description="drift mode starts above N + this x "
                                      "sqrt(2 N) (N and sqrt(2 N): the statistic's mean and standard deviation for "
                                      "independent steps)")
    velocity_renew: float = Field(default=0.85, gt=0, description="drift mode, once on, is renewed above this x N "
                                  "(hysteresis)")
    velocity_rate: float = Field(default=0.03, ge=0, lt=1, description="rate of the velocity v fed forward in "
                                 "drift mode (0: none)")
    drift_radius_min: float = Field(default=0.01, gt=0, le=1, description="smallest trust radius in drift mode")
    drift_radius_max: float = Field(default=0.03, gt=0, le=1, description="largest trust radius in drift mode")
    drift_perturbation: float = Field(default=0.025, gt=0, le=0.5, description="smallest perturbation in drift "
                                      "mode, once the level has stopped falling")
    drift_quiet: int = Field(default=3, ge=0, description="iterations without progress before drift_perturbation "
                             "or start_perturbation")
    start_perturbation: float = Field(default=0.025, ge=0, le=0.5, description="smallest perturbation while drift "
                                      "mode may start (within watch_iterations of a strong trend test or a jump), once "
                                      "the level has stopped falling (0: the floor)")
    renew_on_motion: bool = Field(default=True, description="in drift mode the velocity test averages the centre's "
                                  "whole motion per iteration, the fed-forward velocity included (False: its SPSA "
                                  "steps only, as before drift mode)")
    return_memory: int = Field(default=200, ge=0, description="iterations after a significant trend test in which "
                               "an alarm never sends the centre back")
    explore_start: int = Field(default=12, ge=0, description="in the first explore_window iterations, the plateau "
                               "search starts after this many iterations without progress (0: no plateau search)")
    explore_window: int = Field(default=80, ge=0, description="iterations from the start in which explore_start "
                                "applies")
    explore_after: int = Field(default=0, ge=0, description="after explore_window, the search starts after this "
                               "many iterations without progress (0: never)")
    explore_grow: float = Field(default=2.0, gt=1, description="radius factor per iteration of the search")
    explore_progress: int = Field(default=1, ge=0, description="the search may start only while the running level "
                                  "has fallen at most this many times since the start")
    explore_iterations: int = Field(default=20, ge=1, description="a search that finds no lower level in this many "
                                    "iterations is undone")
    explore_gain: float = Field(default=1.0, gt=0, description="the search has found a lower level when the running "
                                "level falls this many robust noise scales (its start's) below its start")
    explore_slack: float = Field(default=0.5, ge=0, description="slack of the search's CUSUM of the pair means "
                                 "above the level at its start, robust noise scales")
    explore_threshold: float = Field(default=2.5, gt=0, description="the search is undone when that CUSUM passes "
                                     "this, robust noise scales")
    return_to_average: bool = Field(default=True, description="the best centre an alarm returns to is the centre's "
                                    "average (rate baseline_rate) when the running level was lowest (False: the "
                                    "centre then)")
    wall_memory: int = Field(default=4, ge=0, description="within this many iterations of a pair whose blocks "
                             "differed beyond outlier_bound scales (one probe over a wall), an alarm goes back to the "
                             "best centre first, even under a drift (0: never under a drift)")
    drift_threshold: float = Field(default=6.0, gt=0, description="drift mode may start only within "
                                   "watch_iterations of a trend test above N + this x sqrt(2 N), or of a jump")
    outlier_bound: float = Field(default=2.5, ge=0, description="after warmup, a difference enters the scale "
                                 "clipped to this many scales, and a pair that differs by more is judged by "
                                 "its lower block plus this many half scales (0: off)")

    @model_validator(mode="after")
    def _drift_ordered(self) -> TrendOptions:
        if not self.drift_radius_min <= self.drift_radius_max:
            raise ValueError("need drift_radius_min <= drift_radius_max")
        return self


class TrendSPSA(TrackingSPSA):
    """``tracking-spsa`` with a trend test, a velocity test and drift mode (module docstring)."""

    def __init__(self, space: ParameterSpace, options: Mapping | TrendOptions | None = None, seed: int = 0):
        super().__init__(space, options_model(TrendOptions, options), seed)
        n = len(space)
        self._c_floor = self.options.c_min * max(1.0, n / 2) ** DIMENSION_EXPONENT  # probe floor per dimension
        self._slope = [0.0] * n  # exponential average of u_i
        self._slope2 = 0.0  # exponential average of u_i^2 = z^2 (the same for every i)
        self._path = [0.0] * n  # exponential average of the centre's SPSA steps (velocity test)
        self._path2 = 0.0  # exponential average of the mean squared step
        self._velocity = [0.0] * n  # exponential average of the steps, fed forward in drift mode
        self._watch_left = 0  # iterations left of the watch
        self._start_left = 0  # iterations left in which the velocity test may start drift mode
        self._drift_left = 0  # iterations left of drift mode
        self._since_trend = 1 << 30  # iterations since the last significant trend test
        self.trends = 0  # watches started (one renewed before it ran out counts once)
        self.drifts = 0  # drift modes started
        self._minus: dict[str, float] | None = None  # the iteration's second probe (working units), once built
        self._exploring = False  # the plateau search is on
        self._return_iteration = -(1 << 30)  # the iteration of the last return to the best centre
        self._since_split = 1 << 30  # iterations since a pair's two blocks differed beyond outlier_bound scales
        self._x_average = list(self._x)  # the centre's exponential average (rate baseline_rate)
        self._recent_d: list[float] = []  # the last explore_start |d|, for the search's robust scale
        self._progress = 0  # falls of the running level (settling's progress) since the start
        self._explore_from = 0  # the settling clock when the last search ended (0: since progress)
        self._explore_backoff = 1  # the wait's factor, doubled by each search undone since progress
        self._explore_x = list(self._x)  # centre, radii and running level when the search started
        self._explore_rho = list(self._rho)
        self._explore_ref = 0.0
        self._explore_scale = 0.0  # the search's robust noise scale
        self._explore_cusum = 0.0  # CUSUM of the pair means above that level (robust scales)
        self._explore_age = 0  # iterations of the search
        self.explorations = 0  # plateau searches started
        self.reverts = 0  # searches undone (the cost rose: a minimum)

    def _settle(self) -> float:
        # a watch suspends settling: small probes would take the tests' power
        return 1.0 if self._watch_left else super()._settle()

    def _probe_floor(self) -> float:
        floor = self._c_floor * self._settle()
        o = self.options
        if self._settled >= o.drift_quiet:  # the level has stopped falling: the centre is not descending
            if self._drift_left and floor < o.drift_perturbation:
                return o.drift_perturbation
            if self._start_left and floor < o.start_perturbation:
                # a drift is suspected: wider probes measure the lag's slope better while the tests decide
                return o.start_perturbation
        return floor

    def _start_drift(self) -> None:
        if not self._drift_left:
            self.drifts += 1
        self._drift_left = self.options.watch_iterations

    # The hot path: tracking-spsa's _propose and _observe with the tests fused into their loops
    # over the parameters (one pass each; adaptix bench adapter times it).

    def _propose(self) -> dict[str, float]:
        if self._y_plus is not None:  # the second block of an iteration: the probe at x - c Delta
            if self._minus is None:  # not kept in the state: rebuilt after a resume, the same numbers
                self._probes()
            return self._minus
        row = self._iterations % self._rounds
        if row == 0:
            # one generator call per round (cheaper than choice()): N random column signs
            bits = int(self._rng.integers(0, 1 << len(self._x)))
            self._signs = [1.0 if (bits >> i) & 1 else -1.0 for i in range(len(self._x))]
        # Sylvester-Hadamard entry H[row, i] = (-1)^popcount(row & i)
        self._delta = [-s if (row & i).bit_count() & 1 else s for i, s in enumerate(self._signs)]
        return self._probes()

    def _probes(self) -> dict[str, float]:
        """Both probes of the iteration, x +- c Delta, in working units (the box's projection
        inlined); the minus probe is kept for the second block."""
        o = self.options
        lo, hi, ratio = self._probe_floor(), o.c_max, o.c_ratio
        plus, minus = {}, {}
        for (name, low, width, high), xi, r, di in zip(self.box._rows, self._x, self._rho, self._delta):
            c = ratio * r
            c = (hi if c > hi else (lo if c < lo else c)) * di
            v = xi + c
            v = low + (1.0 if v > 1.0 else (0.0 if v < 0.0 else v)) * width
            plus[name] = high if v > high else (low if v < low else v)
            v = xi - c
            v = low + (1.0 if v > 1.0 else (0.0 if v < 0.0 else v)) * width
            minus[name] = high if v > high else (low if v < low else v)
        self._minus = minus
        return plus

    def _observe(self, values: Mapping[str, float], cost: float) -> None:
        if self._y_plus is None:
            self._y_plus = cost
            return
        o = self.options
        told = self._y_plus
        d = told - cost
        self._y_plus_told, self._y_plus, self._minus = told, None, None
        self._iterations += 1
        if self._watch_left:
            self._watch_left -= 1
        if self._start_left:
            self._start_left -= 1
        if self._drift_left:
            self._drift_left -= 1
        self._since_trend += 1
        rate, bound = o.scale_rate, o.outlier_bound
        d2 = d * d
        if self._scale2 is None:
            self._scale2 = d2
        else:
            if bound and self._iterations > o.warmup and d2 > bound * bound * self._scale2:
                # winsorised: one outlier block (a stumble) widens the scale at most (1 + rate (bound^2 - 1))-fold
                d2 = bound * bound * self._scale2
            self._scale2 = (1 - rate) * self._scale2 + rate * d2
        if not self._scale2 > 0:
            return  # no difference seen yet: nothing to learn from
        scale = math.sqrt(self._scale2)
        if bound and (d if d > 0 else -d) > bound * scale:
            # the two blocks disagree beyond the noise: the higher one is taken for an outlier and
            # winsorised, so that one block does not trip the change detector or the acceptance test
            mean = (cost if d > 0 else told) + bound * scale / 2
            self._since_split = 0
        else:
            mean = (told + cost) / 2
            self._since_split += 1
        self._settled += 1
        if self._rejected(mean, scale):  # tracking-spsa's acceptance test undid the long last step
            return
        x = self._x
        before = list(x)
        self._last_mean, self._last_x = mean, before
        z_max, r, b, bv = o.z_max, o.trend_rate, o.velocity_test_rate, o.velocity_rate
        z = d / scale
        z = z_max if z > z_max else (-z_max if z < -z_max else z)
        end_of_round = self._iterations % self._rounds == 0
        rho, total, previous = self._rho, self._sum, self._previous
        rho_low, rho_max, grow, shrink = o.rho_min * self._settle(), o.rho_max, o.grow, o.shrink
        u_max = 1.0 if self._iterations <= o.warmup else o.u_max
        move = z if z < u_max else u_max
        move = move if move > -u_max else -u_max  # the step's clip of u_i = z Delta_i (|Delta_i| = 1)
        slope, path, velocity = self._slope, self._path, self._velocity
        # u_i^2 = z^2 for every i (Delta_i = +-1): one average of it serves every parameter
        self._slope2 += r * (z * z - self._slope2)
        drifting = self._drift_left > 0
        motion = drifting and o.renew_on_motion  # the velocity test sees the fed-forward velocity too
        low, high = o.drift_radius_min, o.drift_radius_max
        longest = slope_total = path_total = step2 = 0.0
        for i, (di, xi, ri, mi, pi, vi) in enumerate(zip(self._delta, before, rho, slope, path, velocity)):
            v = xi - ri * move * di
            v = 1.0 if v > 1.0 else (0.0 if v < 0.0 else v)
            step = v - xi
            s2 = step * step
            step2 += s2
            if s2 > longest:
                longest = s2
            u = z * di
            if end_of_round:  # Rprop on the round's sums
                agreement = (total[i] + u) * previous[i]
                if agreement > 0:
                    rho[i] = rho_max if ri * grow > rho_max else ri * grow
                elif agreement < 0:
                    rho[i] = rho_low if ri * shrink < rho_low else ri * shrink
                previous[i], total[i] = total[i] + u, 0.0
            else:
                total[i] += u
            m = slope[i] = mi + r * (u - mi)
            slope_total += m * m
            path_total += pi * pi  # the velocity test reads the averages before this step
            vi = velocity[i] = vi + bv * (step - vi)
            path[i] = pi + b * ((step + vi if motion else step) - pi)
            if drifting:  # drift mode: radii kept in [low, high], the velocity fed forward
                ri = rho[i]
                rho[i] = high if ri > high else (low if ri < low else ri)
                v += vi
                v = 1.0 if v > 1.0 else (0.0 if v < 0.0 else v)
            x[i] = v
        self._last_step = math.sqrt(longest)  # the longest coordinate step
        events = self.returns + self.jumps
        self._watch(mean, scale)
        if self.returns + self.jumps != events:
            self._exploring = False  # the detector moved the centre or widened the radii: no test on this step
            return
        n = len(slope)
        # with no slope each average has variance r / (2 - r) E[u_i^2]: T is about chi-square, N dof
        trend = slope_total * (2 - r) / (r * self._slope2) if self._iterations > o.warmup and self._slope2 > 0 else 0
        if trend > n + o.drift_threshold * math.sqrt(2 * n):
            # strong enough that a cost which does not depend on the parameters rarely gets here in a run
            self._start_left = o.watch_iterations
        if trend > n + o.trend_threshold * math.sqrt(2 * n):
            self._since_trend = 0
            if not self._watch_left:
                self.trends += 1
            self._watch_left = o.watch_iterations
            if self._drift_left:
                self._drift_left = o.watch_iterations
        if self._drift_left:  # hysteresis: a drift already seen is renewed below the start's threshold
            velocity_bound = o.velocity_renew * n
        else:
            velocity_bound = n + o.velocity_threshold * math.sqrt(2 * n)
        if (self._watch_left and (self._drift_left or self._start_left) and self._path2 > 0
                and path_total * (2 - b) / (b * self._path2) > velocity_bound):
            self._watch_left = o.watch_iterations
            self._start_drift()
        self._path2 += b * (step2 / n - self._path2)
        if o.explore_start:
            self._explore(mean, d, trend < n)

    def _explore(self, mean: float, d: float, no_slope: bool) -> None:
        """The plateau search (module docstring): widen the radii while the level neither falls nor rises."""
        o = self.options
        if not self._exploring:
            if self._iterations > o.explore_window and not o.explore_after:
                return
            recent = self._recent_d
            recent.append(d if d > 0 else -d)
            if len(recent) > o.explore_start:
                del recent[0]
            if self._settled == 0:  # the level fell (or the plant changed): the waits start again
                self._explore_from, self._explore_backoff = 0, 1
                if self._iterations > 1:
                    self._progress += 1
                return
            if self._iterations <= o.explore_window and self._progress <= o.explore_progress:
                # no descent yet (a descent makes progress every few iterations, noise on a flat cost once or
                # twice in a run)
                wait = o.explore_start
            else:
                wait = o.explore_after
            if (wait and no_slope and not (self._watch_left or self._drift_left)
                    and self._settled - self._explore_from >= wait * self._explore_backoff):
                # the noise's scale, robust to outlier blocks (heavy tails widen s, not the median): for a
                # difference d ~ N(0, 2 sigma^2) median |d| / 0.6745 = sqrt(2) sigma, s on a flat cost
                scale = statistics.median(recent) / 0.6745
                if not scale > 0:
                    return
                self._exploring = True
                self._explore_x, self._explore_rho = list(self._x), list(self._rho)
                # judged in the scale at its start, the noise's on a flat cost: wider probes widen the scale
                # wherever the cost has structure, and a rise measured in it would read smaller
                self._explore_ref, self._explore_scale = self._level, scale
                self._explore_cusum, self._explore_age = 0.0, 0
                self.explorations += 1
            return
        s0 = self._explore_scale
        if self._level < self._explore_ref - o.explore_gain * s0:
            self._exploring = False  # found a lower level: the radii stay wide, Rprop narrows them as it descends
            self._explore_from, self._explore_backoff = self._settled, 1
            return
        self._explore_age += 1
        self._explore_cusum = max(0.0, self._explore_cusum + (mean - self._explore_ref) / s0 - o.explore_slack)
        if self._explore_cusum > o.explore_threshold or self._explore_age >= o.explore_iterations:
            # the cost rises around the centre (a minimum, not a plateau) or nothing lower was found: undo,
            # and wait twice as long from here
            self._x, self._rho = list(self._explore_x), list(self._explore_rho)
            self._last_mean = None
            self._exploring = False
            self._explore_from, self._explore_backoff = self._settled, 2 * self._explore_backoff
            self.reverts += 1
            return
        top, grow = o.rho_max, o.explore_grow
        self._rho = [top if r * grow > top else r * grow for r in self._rho]

    def _watch(self, level: float, scale: float) -> None:
        o = self.options
        if self._drift_left or self._since_trend <= o.return_memory:
            if not (o.wall_memory and self._since_split <= o.wall_memory):
                # under a drift the best centre is stale: an alarm is a changed plant, never a wall
                self._since_return = 0
            elif self._iterations - self._return_iteration > o.return_window:
                # a wall (module docstring): an alarm now goes back to the best centre first, and one soon
                # after that return is a changed plant, as without a drift
                self._since_return = o.return_window + 1
        if o.return_to_average:
            # the centre averaged as the running level averages the pair means (rate baseline_rate): the
            # level lags the centre by about 1 / rate iterations, so the centre when the level is lowest is
            # where the centre went after it, on an optimum beside a cliff over its edge
            rate = o.baseline_rate
            self._x_average = [a + rate * (x - a) for a, x in zip(self._x_average, self._x)]
        jumps, best, returns = self.jumps, self._best_level, self.returns
        super()._watch(level, scale)
        if self.returns != returns:
            self._return_iteration = self._iterations
        if o.return_to_average and self.jumps == jumps and self._best_level != best:
            self._best_x = list(self._x_average)
        if self.jumps != jumps:
            # a changed plant may keep changing: watch it; the velocity test may start drift mode
            if not self._watch_left:
                self.trends += 1
            self._watch_left = self._start_left = self.options.watch_iterations

    def _state(self) -> dict[str, Any]:
        return {**super()._state(), "slope": list(self._slope), "slope2": self._slope2, "path": list(self._path),
                "path2": self._path2, "velocity": list(self._velocity), "watch_left": self._watch_left,
                "drift_left": self._drift_left, "start_left": self._start_left, "since_trend": self._since_trend,
                "trends": self.trends, "drifts": self.drifts, "exploring": self._exploring,
                "progress": self._progress, "recent_d": list(self._recent_d), "x_average": list(self._x_average),
                "since_split": self._since_split, "return_iteration": self._return_iteration,
                "explore_from": self._explore_from, "explore_backoff": self._explore_backoff,
                "explore_x": list(self._explore_x),
                "explore_rho": list(self._explore_rho), "explore_ref": self._explore_ref,
                "explore_scale": self._explore_scale, "explore_age": self._explore_age,
                "explore_cusum": self._explore_cusum, "explorations": self.explorations, "reverts": self.reverts}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        super()._load_state(state)
        self._slope = [float(v) for v in state["slope"]]
        self._slope2 = float(state["slope2"])
        self._path = [float(v) for v in state["path"]]
        self._path2 = float(state["path2"])
        self._velocity = [float(v) for v in state["velocity"]]
        self._watch_left = int(state["watch_left"])
        self._drift_left = int(state["drift_left"])
        self._start_left = int(state["start_left"])
        self._since_trend = int(state["since_trend"])
        self.trends = int(state["trends"])
        self.drifts = int(state["drifts"])
        self._exploring = bool(state["exploring"])
        self._recent_d = [float(v) for v in state["recent_d"]]
        self._x_average = [float(v) for v in state["x_average"]]
        self._since_split = int(state["since_split"])
        self._return_iteration = int(state["return_iteration"])
        self._progress = int(state["progress"])
        self._explore_from = int(state["explore_from"])
        self._explore_backoff = int(state["explore_backoff"])
        self._explore_x = [float(v) for v in state["explore_x"]]
        self._explore_rho = [float(v) for v in state["explore_rho"]]
        self._explore_ref = float(state["explore_ref"])
        self._explore_cusum = float(state["explore_cusum"])
        self._explore_scale = float(state["explore_scale"])
        self._explore_age = int(state["explore_age"])
        self.explorations = int(state["explorations"])
        self.reverts = int(state["reverts"])

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "trends": self.trends, "drifts": self.drifts,
                "explorations": self.explorations, "reverts": self.reverts}
