"""Identification: the Section 3.3 target model from recorded tracks (:func:`fit_target`),
and the Section 3.2 roll response from steps flown in JSBSim (:mod:`.roll`).

:func:`fit_target` estimates the stochastic target model of Section 3.3 (σ_a, the turn-rate
window h with σ̄, σ_f, ν1, ν2, the minimum turn radius ϱ and the top speed v̄) from target tracks
(replay CSVs ``t,x,y``, :func:`uavtrack.sim.read_track_csv`, or :class:`~uavtrack.sim.Track`
objects), with 95 % intervals, a goodness-of-fit check on held-out data and a ``[target]`` TOML
section that a config includes with ``target = "FILE"`` (:mod:`uavtrack.config`). The command
line is ``uavtrack fit-target``; the figure is ``uavtrack plot target-fit``
(:func:`uavtrack.plots.target_fit`).

The estimator
-------------

**The model, per hold of T seconds** (``src/model/target.rs``): from speed v, draw
a ~ N(0, σ_a²) and ω̃ ~ N(0, h(v/v̄)²); the end speed is v' = clamp(v + aT, 0, v̄), the turn rate
ω = clamp(ω̃, ±min(v, v')/ϱ), and (ω, a) are held over the hold (eq. 4, exact, the speed
saturating at 0 and v̄). Given the start speed v, one hold's (v', ω) therefore has the likelihood

- speed: φ((v' − v)/(Tσ_a))/(Tσ_a) for 0 < v' < v̄; P(a ≤ −v/T) = Φ(−v/(Tσ_a)) when the
  target stopped (v' = 0, censored below); P(a ≥ (v̄ − v)/T) when it reached v̄ (censored above);
- turn: φ(ω/h)/h for |ω| < b = min(v, v')/ϱ, with h = h(v/v̄); P(ω̃ ≥ b) = Φ(−b/h) when |ω|
  sits at the bound b (censored; the saturated share is what ϱ explains). A hold with b = 0
  (it starts or ends at a standstill) turns by exactly 0 in the model and carries no
  information about h.

Because the model is Markov in the speed, the holds' likelihoods multiply given their start
speeds: this is a conditional likelihood, and it needs no model of where the tracks start.

**Holds from a track.** Each track is cut into consecutive, non-overlapping holds of T seconds
from its first sample (T must be a whole multiple of the track's sample interval dt, at least
2 for these chords; "Noisy and sparse tracks" below takes T = dt; a track whose times are not
uniform, within the gap limit below, is first resampled linearly onto a uniform grid of
interval T/m, m the number of median intervals in T, rounded).
The chords between consecutive samples give the speed |Δp|/dt and the heading of the motion at
the chord's midpoint; within a hold the model's speed and heading are linear in time, so the
speeds and headings at the hold's start and end are extrapolated from the two chords next to
each end (1.5·c₀ − 0.5·c₁: exact for a linear profile; each chord's speed is first divided by
sin(α/2)/(α/2), the ratio of chord to arc for a heading change α per interval). A chord slower
than ``stopped`` (0.1 m/s) has no heading: the heading is held from the last moving chord, and
a boundary speed below ``stopped`` counts as 0. Per hold this gives the start speed v, the
end speed v', the heading change Δψ = ωT and the displacement (dx, dy) along and across the
start heading; Δψ, dx and dy are what the goodness-of-fit check compares with the model. On
tracks simulated from the model with the same T, v, v' and ωT are recovered to 1e-6 m/s and
rad (median), 0.05 m/s and 0.005 rad at worst (where the speed saturates inside the chords
next to a hold's end).

**v̄ and ϱ are bounds**, and their maximum-likelihood estimates are extremes (the largest speed
seen; the smallest radius min(v, v')/|ω| seen), which one bad sample or one manoeuvre the model
cannot make (a vehicle pulling away from a stop into a turn has v ≈ 0 and ω ≠ 0) would decide.
We use quantiles instead: v̄ is the 0.999 quantile (``speed_quantile``) of the holds' boundary
speeds v and v', and ϱ the 0.01 quantile (``radius_quantile``) of r = min(v, v')/|ω| over the
moving holds (min(v, v') ≥ ``stopped``; r = ∞ for a hold that does not turn). On data from the
model both are exact as long as the atom at the bound is larger than the quantile's tail: the
model puts mass on v' = v̄ exactly (Table 4 tracks: 0.4 % of the boundary speeds, above 0.1 %)
and on |ω| = b exactly (Table 4: 17 % of the moving holds, above 1 %). Boundary speeds above
the fitted v̄ are clipped to it (and censored above), and holds that turn tighter than ϱ are
censored at the bound, as the model would have them.

**σ_a and the window** are then maximum-likelihood estimates given v̄ and ϱ: σ_a from the
censored normal speed likelihood (a one-dimensional bounded search), and (σ̄, σ_f, ν1, ν2) from
the censored turn likelihood (L-BFGS-B over unconstrained coordinates that keep σ̄ > 0,
0 < σ_f < σ̄ and 0 < ν1 < ν2 < 1; started from seven windows and the best kept). The window
is C¹ in its parameters, so the search is smooth.

**Intervals: a moving-block bootstrap over holds**, percentile 95 % intervals from
``bootstrap`` (200) replicates, seeded (``seed``), so every run gives the same numbers. Each
replicate draws blocks of ``block`` seconds (30 s) of consecutive fitted holds of a track, with
replacement, and repeats the whole estimator (quantiles, censoring, both likelihoods). We chose
the bootstrap over the observed information because two of the seven estimates are quantiles
(no Hessian), and because on real traffic the model is wrong: the information matrix then no
longer measures the uncertainty, and neighbouring holds are dependent (a turn spans holds; a
stop spans holds), which the blocks keep together. On data from the model (Table 4; 12 data
sets of six 21-minute tracks, 2-s holds) the intervals covered the true value 80 times in 84
(95 %; an interval within 0.1 % of the truth counted as covering it, since those of v̄ and ϱ
collapse onto the atom at the bound). A window parameter that the search leaves at a bound of
its coordinates (ν1 or ν2 → 0 or 1, σ_f → 0 or σ̄) is marked "at the search's bound": the data
push the window's shape out of the family there, and its interval is degenerate.

**Held-out holds.** Every fourth hold of each track (hold numbers 3, 7, 11, … counting from 0;
``heldout_every``) is left out of the fit. For those holds, ``predictions`` (20) samples of the
fitted model are drawn per hold from its observed start speed with
:func:`uavtrack.model.sample_target`, and the distributions of dx, dy and Δψ are compared with
the observed ones: :attr:`TargetFit.gof` holds the two-sample Kolmogorov–Smirnov distances, and
:func:`uavtrack.plots.target_fit` draws the quantile–quantile plots. Section 3.3 does not
describe road traffic well — speeds sit at a limit or at 0, turns happen at intersections, at a
few speeds — and the fit says so there: the heading change of a car is mostly exactly 0 with
tails at the intersections, which a normal turn rate cannot reproduce. On six 20-minute drives
of the simulator's road target (``uavtrack target-track --target road --seed S --minutes 20``,
S = 101…106; ``uavtrack fit-target --period 2``) 87 % of the held-out holds keep their heading
within 0.5° against 17 % of the model's samples, and the Kolmogorov–Smirnov distances are 0.07
(dx), 0.44 (dy) and 0.44 (Δψ), against at most 0.04 on tracks of the model itself.

**Noisy and sparse tracks** (issue 24). A GPS log is not exact: fixes every second, a few
metres of noise. Taken as exact, its noise is fitted as motion (on four 20-minute 1-Hz
tracks of a known model with 3 m of noise, at T = 2 s: v̄ 3.0×, σ_a 7.8× the truth, ϱ 1/40 of
it).
:func:`fit_target` therefore

1. *states the noise model*: independent white Gaussian errors N(0, σ_n²) on x and on y
   at every sample (m);
2. *estimates σ_n* from the second differences of the positions (:func:`.smooth.noise_std`:
   exact for motion whose acceleration is held over whole sample intervals, as the model's
   is), or takes it (``position_noise``, ``--position-noise M``); where its error on a
   chord's speed, √2·σ_n/dt, is below :data:`NEGLIGIBLE_NOISE` (0.1 m/s) the tracks are
   taken as exact, as before;
3. *smooths*: a Rauch–Tung–Striebel smoother over a constant-velocity model with white
   acceleration (:mod:`.smooth`; its density q from the second differences over 5 s) gives
   positions and velocities at every sample, and each hold's start and end speeds and
   headings are the smoothed velocities at its first and last samples, so a hold may be one
   sample interval long (1-Hz logs at T = dt; exact tracks at T = dt are smoothed too, the
   smoother then interpolating them with a cubic spline, which smooths a hold's speed change
   and turn: σ_a and σ̄ about 35 % low on 1-Hz tracks of the model, and the fit warns; they
   are not corrected by simulation, whose search is unstable without noise);
4. *corrects by simulation* (:mod:`.debias`, indirect inference): the smoother leaves some
   noise in the speeds and headings and smooths some motion away, so the estimator above,
   applied to smoothed holds, is biased. The fit searches the parameters whose simulated
   tracks — the Section 3.3 model sampled like the data, from the tracks' start speeds, with
   the same noise, smoothed and estimated by the same code — give the statistics the data
   gave: the estimates, with σ_a's replaced by the mean square of the speed increments over
   5 s (under metres of noise a 1-s hold's speed change is below the smoother's error; over
   5 s it is not). ϱ and the window are estimated on the holds faster than
   :data:`TURN_FLOOR` (3) times the smoother's velocity error: slower headings are noise,
   which leaves ϱ (the tight turns of slow holds) and the window's rise ν1 poorly
   identified, as the table says.

On the four tracks above (T = 1 s, 3600 fitted holds) the corrected estimates are within
3 % of the truth for v̄, σ̄, σ_f and ν2 and 12 % for σ_a, at 2 m and at 3 m of noise
(``tests/test_identify_noise.py`` states the tolerances). A noise-corrected fit has no
bootstrap intervals (each replicate would repeat the simulated search), and its goodness of
fit compares the held-out holds with the simulated holds at the fitted values (noise and
smoother included).

**When the model does not fit**, :attr:`TargetFit.warnings` (printed with the table and
written into the TOML) says so: a held-out Kolmogorov–Smirnov distance above
:data:`KS_LEVEL` (0.1) or the two-sample test's 1 % critical value 1.63·√(1/n + 1/m), if
larger (on tracks of the model itself: at most 0.06; on the generated road traffic 0.44);
window parameters at the search's bound; a correction for the noise that did not converge.

**Limits.** The parameters are per hold of T seconds: use the fit with ``[solver] period = T``
(the written TOML says which). The noise must be white: a receiver's own filter makes it
correlated in time, and correlated noise looks like motion here. Tracks are refused
(:class:`~uavtrack.exceptions.TrackFileError`, naming the file, the line and the reason) when
a value is not finite, the times do not increase, a sample interval exceeds 2.5 times the
median (a gap: split the track there), the period is not a whole multiple of the sample
interval, the track covers fewer than two holds, or the target never moves; noisy tracks
fitted together must share their sample interval.

**The package**, bottom up (each module imports only those listed before it;
``tests/test_layers.py`` checks it):

- :mod:`.smooth`: the noise estimate and the RTS smoother; :mod:`.holds`: holds from a
  track (:class:`Holds`, :func:`track_holds`); :mod:`.window`: the
  turn-rate window h(ν) (:func:`window`) and the coordinates the search runs in;
  :mod:`.configs`: a fit in configs (:data:`PARTS`, the overrides, the speed axis); and, apart,
  :mod:`.roll`: roll-command steps in JSBSim into a roll-library CSV (:func:`identify_roll
  <uavtrack.identify.roll.identify_roll>`, also importable as :mod:`uavtrack.identify_roll`);
- :mod:`.estimate`: the seven estimates (:data:`PARAMETERS`, :class:`Estimate`);
  :mod:`.heldout`: the model's predictions of the held-out holds and their Kolmogorov–Smirnov
  distances; :mod:`.output`: the text table and the ``[target]`` section; :mod:`.debias`: the
  correction by simulation of the estimates of noisy tracks;
- :mod:`.fit`: :func:`fit_target` and its result :class:`TargetFit`, whose methods are those of
  :mod:`.configs`, :mod:`.heldout` and :mod:`.output`.

The target-fit names are importable from here; :mod:`.roll` is not imported by it (it loads
the JSBSim truth model).

Example::

    fit = uavtrack.fit_target(["drive1.csv", "drive2.csv"], period=2.0)
    print(fit.table())
    fit.write("target.toml")          # then, in a config: target = "target.toml"
    cfg = fit.apply(uavtrack.load_preset("quick-stochastic"))
"""

from uavtrack.identify.configs import PARTS
from uavtrack.identify.estimate import PARAMETERS, Estimate
from uavtrack.identify.fit import KS_LEVEL, NEGLIGIBLE_NOISE, TURN_FLOOR, TargetFit, fit_target
from uavtrack.identify.holds import GAP_FACTOR, Holds, track_holds
from uavtrack.identify.holds import Array as Array
from uavtrack.identify.window import window

__all__ = [
    "GAP_FACTOR",
    "KS_LEVEL",
    "NEGLIGIBLE_NOISE",
    "PARAMETERS",
    "PARTS",
    "TURN_FLOOR",
    "Estimate",
    "Holds",
    "TargetFit",
    "fit_target",
    "track_holds",
    "window",
]
