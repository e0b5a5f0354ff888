"""Each headline result of Schäfer et al. (2004) checked against a band.

Pure Python (no numpy, no Snakemake): every band is a function of plain numbers (or lists of
numbers) that returns a Verdict (verdict, measured), `verdict` one of "pass", "fail", "n.a." and
`measured` the number the verdict rests on, as text. The summary (summary.py) measures the
numbers on the collected files; tests/test_verdicts.py checks every band with synthetic numbers.

Rules shared by all bands:
- n.a.: the run a band needs ends before the band's time (a run that reaches the time within
  REL_TOL counts as reaching it). Then `measured` gives the reason ("run ends at 20 orbits, band
  at 100 orbits"); a shorter run is never judged on another time.
- n.a. too for a value given as None: the run that measures it is not part of the study.
- a measured value that is not a finite number (nan: nothing to measure, e.g. no profile bin
  at the radius) fails: a band cannot pass on missing data.
- the bands are the project's fixed acceptance criteria; none is loosened to make a run pass. Where a band speaks of "the migration
  run", both branches (fixed and growing mass) must satisfy it, as the paper reports both.

BANDS lists each band's figure, quantity, band text and paper value (in the order of the
summary); the functions are named after the keys.
"""
from __future__ import annotations

import math
from collections import namedtuple

PASS, FAIL, NA = "pass", "fail", "n.a."
VERDICTS = (PASS, FAIL, NA)
REL_TOL = 1e-3          # a run ending at 99.95 orbits reaches a band at 100 orbits

Verdict = namedtuple("Verdict", "verdict measured")

# key: (figure, quantity, band, paper value)
BANDS = {
    "gap_depth": ("2", "gap depth Sigma(5.2 AU)/Sigma_0 after 100 orbits, planet accreting at fixed mass",
                  "<= 0.05", "< 0.01 (more than two orders of magnitude)"),
    "outer_disc": ("2", "Sigma/Sigma_0 averaged over 7-9 AU after 100 orbits (the outer disc is still there)",
                   ">= 0.5", "outer disc kept"),
    "gap_width": ("3", "gap width at half the edge peaks, nu0 vs 2 nu0 vs 4 nu0",
                  "within 25 % of each other: (max - min)/max <= 0.25", "gap width depends only weakly on nu"),
    "inner_loss": ("3", "mass lost through the inner boundary (fraction of the initial disc mass)",
                   "increases with nu (strictly, 1 < 2 < 4 nu0)", "increases with nu"),
    "depth_order": ("4", "gap depth Sigma(5.2 AU)/Sigma_0 after 100 orbits vs H/r",
                    "ordered: H/r 0.025 deeper than 0.05, deeper than 0.1", "deeper for smaller H/r"),
    "a_fixed": ("5", "a of the fixed-mass planet at 20 kyr [AU]", "4.5 +- 0.4 (4.1-4.9)", "4.5"),
    "a_growing": ("5", "a of the growing planet at 30.9 kyr [AU]", "below the fixed-mass planet's at 30.9 kyr",
                  "4.27"),
    "e_single": ("5", "single planet's eccentricity (max over the run, both branches)", "< 0.05", "stays small"),
    "rate_start": ("6", "accretion rate at the start [Mjup/yr] (first smoothed value, both branches)",
                   "2.5e-4 within a factor 3 (8.33e-5 - 7.5e-4)", "2.5e-4 (at first)"),
    "rate_15kyr": ("6", "accretion rate at 15 kyr [Mjup/yr] (smoothed, both branches)",
                   "2.5e-5 within a factor 3 (8.33e-6 - 7.5e-5)", "2.5e-5"),
    "m_growing": ("6", "growing planet's mass at 30.9 kyr [Mjup]", ">= 1.5", "about 2 (doubled)"),
    "migration_disc": ("5-6", "disc mass end / start, migration run (both branches)", "0.03-0.3",
                       "about 0.1 (nearly an order of magnitude)"),
    "inner_disc": ("7", "inner disc (r < 4 AU) mass after 200 inner orbits / its initial mass", "< 0.1",
                   "~0 (gone)"),
    "capture": ("8", "2:1 capture: first time the period ratio enters 2.00 +- 0.05 and stays there >= 5 kyr [yr]",
                "captured and held >= 5 kyr, capture before 20 kyr", "about 7500"),
    "e_two": ("9", "eccentricities at 30 kyr inner; outer", "inner >= 0.05, outer >= 0.03", "0.18; 0.1"),
    "two_planet_disc": ("7-9", "disc mass end / start, two planets", "0.3-0.8", "0.56 (0.01 -> 5.64e-3 Msun)"),
    "ring_nu": ("A.1-A.5", "ring: effective nu / nu0, nu only; nu + bulk + XSPH",
                "each within 10 % of nu0 (0.9-1.1)", "unchanged (same as physical nu only)"),
    "ring_bulk": ("A.1-A.5", "ring: effective nu of bulk viscosity alone (nu = 0) [nu0]", "< 0.09", "< 0.09"),
}


# ------------------------------------------------------------------ helpers
def g(v, digits=3):
    """A number as short text ('nan' for None or a non-finite value)."""
    if v is None or not isinstance(v, (int, float)) or not math.isfinite(v):
        return "nan"
    return f"{v:.{digits}g}"


def finite(*values):
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def too_short(t_end, t_band, unit):
    """Verdict n.a. if a run ending at t_end does not reach the band's time t_band, else None."""
    if not finite(t_end) or t_end < t_band * (1.0 - REL_TOL):
        return Verdict(NA, f"run ends at {g(t_end, 4)} {unit}, band at {t_band:g} {unit}")
    return None


def _missing(have, need, what):
    """Verdict n.a. if the sweep values `need` are not all among the keys of `have`, else None."""
    keys = {float(k) for k in have}
    lack = [f"{v:g}" for v in need if float(v) not in keys]
    return Verdict(NA, f"the {what} sweep lacks " + ", ".join(lack)) if lack else None


def _judge(ok, measured, *values):
    """pass if ok(*values) else fail; n.a. if a value is None (its run is not part of the study),
    fail if one is not a finite number."""
    if any(v is None for v in values):
        return Verdict(NA, "not measured: its run is not part of this study")
    if not finite(*values):
        return Verdict(FAIL, f"{measured} (not measurable)")
    return Verdict(PASS if ok(*values) else FAIL, measured)


def _gap_edge(r, q, j, step, level):
    """The radius where q first rises to `level` walking from bin j in direction step (-1 in,
    +1 out) over the contiguous bins with finite q < level, linearly interpolated between the
    last bin inside and the first outside (the last bin inside if the walk reaches the end of
    the profile or a nan). None if q at bin j is not below level."""
    if not (math.isfinite(q[j]) and q[j] < level):
        return None
    i = j
    while 0 <= i + step < len(r) and math.isfinite(q[i + step]) and q[i + step] < level:
        i += step
    k = i + step
    if not 0 <= k < len(r) or not math.isfinite(q[k]):
        return r[i]
    return r[i] + (level - q[i]) / (q[k] - q[i]) * (r[k] - r[i])


def gap_width(r, q, r0=5.2, level=0.5):
    """Radial extent [AU] of the region around r0 where q = Sigma/Sigma_0 < level.

    r: bin centres (ascending); q: the ratio at the bin centres (nan where Sigma_0 = 0). Starting
    at the bin nearest r0, the gap extends over the contiguous bins with q < level; each edge is
    where q crosses `level`, linearly interpolated between the last bin inside and the first
    outside (the outermost bin centre if the gap reaches the end of the profile). 0 if q >= level
    at the bin nearest r0 (no gap)."""
    r, q = [float(v) for v in r], [float(v) for v in q]
    if not r:
        return float("nan")
    j = min(range(len(r)), key=lambda i: abs(r[i] - r0))
    inner = _gap_edge(r, q, j, -1, level)
    if inner is None:
        return 0.0
    return _gap_edge(r, q, j, +1, level) - inner


def gap_width_at_edges(r, q, r0=5.2, reach=3.0, frac=0.5):
    """Radial extent [AU] of the gap around r0 measured against its own edges: on each side the
    edge is where q first rises to `frac` of that side's peak, the largest q within `reach` AU of
    r0 (inner: r0 - reach to r0, outer: r0 to r0 + reach). The level of the disc around the gap
    sets the edges, so a disc whose inner part has drained as a whole (q < 0.5 of its start at
    every radius inside the gap) still has a gap of the width its edges give; `gap_width` at 0.5
    would run to the inner boundary there.

    r, q as in `gap_width`. nan if a side has no finite value, 0 if q at the bin nearest r0 is
    not below frac of both peaks (no gap)."""
    r, q = [float(v) for v in r], [float(v) for v in q]
    if not r:
        return float("nan")
    j = min(range(len(r)), key=lambda i: abs(r[i] - r0))
    peaks = []
    for lo, hi in ((r0 - reach, r0), (r0, r0 + reach)):
        side = [v for x, v in zip(r, q) if lo <= x <= hi and math.isfinite(v)]
        if not side:
            return float("nan")
        peaks.append(max(side))
    inner, outer = (_gap_edge(r, q, j, step, frac * peak) for step, peak in ((-1, peaks[0]), (+1, peaks[1])))
    if inner is None or outer is None:
        return 0.0
    return outer - inner


def capture_time(t, ratio, lo=1.95, hi=2.05, hold=5000.0):
    """First record time at which `ratio` enters [lo, hi] and then stays inside on every record
    (no excursion allowed) for at least `hold` (same units as t), the run reaching t + hold.
    None if there is no such time."""
    t, ratio = [float(v) for v in t], [float(v) for v in ratio]
    n = len(t)
    i = 0
    while i < n:
        if not (math.isfinite(ratio[i]) and lo <= ratio[i] <= hi):
            i += 1
            continue
        j = i
        while j + 1 < n and math.isfinite(ratio[j + 1]) and lo <= ratio[j + 1] <= hi:
            j += 1
        if t[j] - t[i] >= hold * (1.0 - REL_TOL):
            return t[i]
        i = j + 1
    return None


# ------------------------------------------------------------------ the bands
def gap_depth(t_end, depth, t_band=100.0):
    """Fig. 2: Sigma(5.2 AU)/Sigma_0 after 100 orbits <= 0.05 (t in orbits)."""
    return too_short(t_end, t_band, "orbits") or _judge(lambda d: d <= 0.05, f"{g(depth)} at {t_band:g} orbits", depth)


def outer_disc(t_end, ratio, t_band=100.0):
    """Fig. 2: Sigma/Sigma_0 averaged over 7-9 AU after 100 orbits >= 0.5."""
    return too_short(t_end, t_band, "orbits") or _judge(lambda q: q >= 0.5, f"{g(ratio)} at {t_band:g} orbits", ratio)


def gap_width_spread(widths, t):
    """Fig. 3: gap widths {nu factor: width [AU]} at time t [orbits] within 25 % of each other,
    (max - min)/max <= 0.25; no gap in every run (all widths 0) fails."""
    na = _missing(widths, (1, 2, 4), "nu")
    if na:
        return na
    widths = {k: v for k, v in widths.items() if float(k) in (1.0, 2.0, 4.0)}
    vals = list(widths.values())
    text = "; ".join(f"{k} nu0: {g(v)} AU" for k, v in widths.items()) + f" at {g(t, 4)} orbits"
    if not vals or not finite(*vals):
        return Verdict(FAIL, f"{text} (not measurable)")
    hi, lo = max(vals), min(vals)
    if hi <= 0:
        return Verdict(FAIL, f"{text}: no gap at 5.2 AU")
    spread = (hi - lo) / hi
    return Verdict(PASS if spread <= 0.25 else FAIL, f"{text}: (max-min)/max = {g(spread)}")


def inner_loss(losses):
    """Fig. 3: mass lost through the inner boundary {nu factor: fraction}, strictly increasing
    with nu (1 < 2 < 4 nu0)."""
    na = _missing(losses, (1, 2, 4), "nu")
    if na:
        return na
    keys = sorted((k for k in losses if float(k) in (1.0, 2.0, 4.0)), key=float)
    vals = [losses[k] for k in keys]
    text = "; ".join(f"{k} nu0: {g(losses[k])}" for k in keys)
    return _judge(lambda *v: all(a < b for a, b in zip(v, v[1:])), text, *vals)


def depth_order(t_end, depths, t_band=100.0):
    """Fig. 4: depth {H/r: Sigma(5.2)/Sigma_0} after 100 orbits, 0.025 < 0.05 < 0.1 (smaller is deeper)."""
    na = too_short(t_end, t_band, "orbits")
    if na:
        return na
    need = [0.025, 0.05, 0.1]
    na = _missing(depths, need, "H/r")
    if na:
        return na
    have = {float(k): v for k, v in depths.items()}
    vals = [have[h] for h in need]
    text = "; ".join(f"H/r={h:g}: {g(v)}" for h, v in zip(need, vals)) + f" at {t_band:g} orbits"
    return _judge(lambda d025, d05, d1: d025 < d05 < d1, text, *vals)


def a_fixed(t_end, a, t_band=20000.0):
    """Fig. 5: a of the fixed-mass planet at 20 kyr in 4.5 +- 0.4 AU (t in yr)."""
    return too_short(t_end, t_band, "yr") or _judge(lambda v: 4.1 <= v <= 4.9, f"{g(a)} AU at {t_band:g} yr", a)


def a_growing(t_end, a_grow, a_fix, t_band=30900.0):
    """Fig. 5: a of the growing planet at 30.9 kyr below the fixed-mass planet's at that time."""
    return too_short(t_end, t_band, "yr") or _judge(
        lambda ag, af: ag < af, f"{g(a_grow)} AU (fixed-mass planet {g(a_fix)} AU) at {t_band:g} yr", a_grow, a_fix)


def e_single(e_max_fixed, e_max_growing, t_end, t_band=30900.0):
    """Fig. 5: the single planet's e stays below 0.05: max over the run, both branches (n.a. until
    both have run to their end: a run still going has not shown that it stays below)."""
    return too_short(t_end, t_band, "yr") or _judge(lambda *e: all(v < 0.05 for v in e),
                  f"max e: fixed {g(e_max_fixed)}, growing {g(e_max_growing)} over {g(t_end, 4)} yr",
                  e_max_fixed, e_max_growing)


def _rate_ok(rate, target):
    return target / 3.0 <= rate <= target * 3.0


def rate_start(rate_fixed, rate_growing, t_first, t_end, t_band=30900.0):
    """Fig. 6: the first smoothed accretion rate of both branches within a factor 3 of 2.5e-4 Mjup/yr
    (n.a. until both have run to their end: the smoothing bins are 1/40 of the run)."""
    return too_short(t_end, t_band, "yr") or _judge(lambda *r: all(_rate_ok(v, 2.5e-4) for v in r),
                  f"fixed {g(rate_fixed)}, growing {g(rate_growing)} at {g(t_first, 4)} yr",
                  rate_fixed, rate_growing)


def rate_15kyr(t_end, rate_fixed, rate_growing, t_rate, t_band=15000.0):
    """Fig. 6: the smoothed accretion rate at 15 kyr of both branches within a factor 3 of 2.5e-5."""
    return too_short(t_end, t_band, "yr") or _judge(
        lambda *r: all(_rate_ok(v, 2.5e-5) for v in r),
        f"fixed {g(rate_fixed)}, growing {g(rate_growing)} at {g(t_rate, 4)} yr", rate_fixed, rate_growing)


def m_growing(t_end, m, t_band=30900.0):
    """Fig. 6: the growing planet's mass at 30.9 kyr >= 1.5 Mjup."""
    return too_short(t_end, t_band, "yr") or _judge(lambda v: v >= 1.5, f"{g(m)} Mjup at {t_band:g} yr", m)


def migration_disc(t_end, ratio_fixed, ratio_growing, t_band=30900.0):
    """Figs. 5-6: disc mass end/start of the migration run in 0.03-0.3 (both branches; start =
    the migration run's own first record, end = its end at 30.9 kyr)."""
    return too_short(t_end, t_band, "yr") or _judge(
        lambda *q: all(0.03 <= v <= 0.3 for v in q),
        f"fixed {g(ratio_fixed)}, growing {g(ratio_growing)} at {g(t_end, 4)} yr", ratio_fixed, ratio_growing)


def inner_disc(t_end, fraction, t_band=200.0):
    """Fig. 7: inner disc (r < 4 AU) mass after 200 inner orbits < 10 % of its initial mass."""
    return too_short(t_end, t_band, "orbits") or _judge(lambda f: f < 0.1, f"{g(fraction)} at {t_band:g} orbits",
                                                          fraction)


def capture(t, ratio, before=20000.0, hold=5000.0, lo=1.95, hi=2.05):
    """Fig. 8: period ratio captured at 2.00 +- 0.05 (capture_time) and held >= 5 kyr, capture
    before 20 kyr (t in yr since the release). Pass once a capture before 20 kyr is found; fail
    once the run has covered 20 + 5 kyr without one; n.a. if it ends earlier."""
    t, ratio = list(t), list(ratio)
    t_end = t[-1] if t else float("nan")
    tc = capture_time(t, ratio, lo, hi, hold)
    last = f"period ratio at the end {g(ratio[-1] if ratio else float('nan'))}"
    if tc is not None and tc < before:
        return Verdict(PASS, f"captured at {g(tc, 4)} yr ({last})")
    if too_short(t_end, before + hold, "yr"):
        return Verdict(NA, f"no capture held {hold:g} yr before {before:g} yr; run ends at {g(t_end, 4)} yr, "
                           f"the band needs {before + hold:g} yr ({last})")
    if tc is not None:
        return Verdict(FAIL, f"captured at {g(tc, 4)} yr, after {before:g} yr ({last})")
    return Verdict(FAIL, f"no capture held {hold:g} yr ({last})")


def e_two(t_end, e_in, e_out, t_band=30000.0):
    """Fig. 9: eccentricities at 30 kyr, inner >= 0.05 and outer >= 0.03."""
    return too_short(t_end, t_band, "yr") or _judge(lambda ei, eo: ei >= 0.05 and eo >= 0.03,
                                                      f"{g(e_in)}; {g(e_out)} at {t_band:g} yr", e_in, e_out)


def two_planet_disc(t_relax_end, t_free_end, ratio, t_relax=200.0, t_free=30000.0):
    """Figs. 7-9: disc mass at the free run's end / at the relaxation's first record in 0.3-0.8
    (the relaxation must reach 200 orbits and the free run 30 kyr)."""
    na = too_short(t_relax_end, t_relax, "orbits")
    if na:
        return Verdict(NA, f"relaxation: {na.measured}")
    na = too_short(t_free_end, t_free, "yr")
    if na:
        return Verdict(NA, f"free run: {na.measured}")
    return _judge(lambda q: 0.3 <= q <= 0.8, f"{g(ratio)} at {g(t_free_end, 4)} yr", ratio)


def ring_nu(nu_only, nu_bulk_xsph):
    """Figs. A.1-A.5: ring effective nu/nu0 with nu only and with nu + bulk + XSPH in 0.9-1.1."""
    return _judge(lambda *n: all(0.9 <= v <= 1.1 for v in n),
                  f"nu only {g(nu_only)}; nu + bulk + XSPH {g(nu_bulk_xsph)}", nu_only, nu_bulk_xsph)


def ring_bulk(nu_bulk):
    """Figs. A.1-A.5: ring effective nu/nu0 of bulk viscosity alone < 0.09."""
    return _judge(lambda n: n < 0.09, g(nu_bulk), nu_bulk)


def count_line(verdicts):
    """'N of M bands pass (K n.a.)' for a list of verdict strings (rows without a band excluded)."""
    n = sum(v == PASS for v in verdicts)
    k = sum(v == NA for v in verdicts)
    return f"{n} of {len(verdicts)} bands pass ({k} n.a.)"
