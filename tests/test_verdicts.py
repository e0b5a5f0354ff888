"""The headline bands (workflow/scripts/verdicts.py) on synthetic numbers: a pass, a fail and an
n.a. case for every band, the band edges exactly as stated in the band table, and the helpers
(gap width, resonance capture, the count line)."""
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow/scripts"))
import verdicts as vd  # noqa: E402

PASS, FAIL, NA = vd.PASS, vd.FAIL, vd.NA
NAN = float("nan")


def _capture_series(t_enter, t_end, dt=20.0, before=2.5, inside=2.0):
    """Period ratio 2.5 until t_enter, 2.0 afterwards, records every dt yr up to t_end."""
    n = int(round(t_end / dt)) + 1
    t = [i * dt for i in range(n)]
    return t, [before if ti < t_enter else inside for ti in t]


# band name -> [(call, expected verdict), ...]: pass, fail and n.a. for every band
CASES = {
    "gap_depth": [(lambda: vd.gap_depth(100.0, 0.05), PASS), (lambda: vd.gap_depth(100.0, 0.0501), FAIL),
                  (lambda: vd.gap_depth(20.0, 0.001), NA), (lambda: vd.gap_depth(100.0, NAN), FAIL)],
    "outer_disc": [(lambda: vd.outer_disc(100.0, 0.5), PASS), (lambda: vd.outer_disc(100.0, 0.49), FAIL),
                   (lambda: vd.outer_disc(50.0, 0.9), NA)],
    "gap_width": [(lambda: vd.gap_width_spread({"1": 1.0, "2": 0.9, "4": 0.75}, 100.0), PASS),
                  (lambda: vd.gap_width_spread({"1": 1.0, "2": 0.9, "4": 0.74}, 100.0), FAIL),
                  (lambda: vd.gap_width_spread({"1": 0.0, "2": 0.0, "4": 0.0}, 100.0), FAIL),
                  (lambda: vd.gap_width_spread({"1": 1.0, "2": 1.0}, 100.0), NA)],
    "inner_loss": [(lambda: vd.inner_loss({"1": 0.1, "2": 0.2, "4": 0.3}), PASS),
                   (lambda: vd.inner_loss({"4": 0.3, "1": 0.1, "2": 0.2}), PASS),    # order of the keys
                   (lambda: vd.inner_loss({"1": 0.1, "2": 0.1, "4": 0.3}), FAIL),    # strictly
                   (lambda: vd.inner_loss({"1": 0.1, "2": 0.3, "4": 0.2}), FAIL),
                   (lambda: vd.inner_loss({"1": 0.1, "4": 0.3}), NA)],
    "depth_order": [(lambda: vd.depth_order(100.0, {"0.1": 0.3, "0.05": 0.02, "0.025": 0.001}), PASS),
                    (lambda: vd.depth_order(100.0, {"0.1": 0.3, "0.05": 0.001, "0.025": 0.02}), FAIL),
                    (lambda: vd.depth_order(20.0, {"0.1": 0.3, "0.05": 0.02, "0.025": 0.001}), NA),
                    (lambda: vd.depth_order(100.0, {"0.1": 0.3, "0.05": 0.02}), NA)],
    "a_fixed": [(lambda: vd.a_fixed(30900.0, 4.1), PASS), (lambda: vd.a_fixed(30900.0, 4.9), PASS),
                (lambda: vd.a_fixed(30900.0, 4.09), FAIL), (lambda: vd.a_fixed(30900.0, 4.91), FAIL),
                (lambda: vd.a_fixed(300.0, 4.5), NA)],
    "a_growing": [(lambda: vd.a_growing(30900.0, 4.27, 4.4), PASS), (lambda: vd.a_growing(30900.0, 4.4, 4.4), FAIL),
                  (lambda: vd.a_growing(20000.0, 4.0, 4.4), NA)],
    "e_single": [(lambda: vd.e_single(0.01, 0.049, 30900.0), PASS), (lambda: vd.e_single(0.01, 0.05, 30900.0), FAIL),
                 (lambda: vd.e_single(0.06, 0.01, 30900.0), FAIL), (lambda: vd.e_single(None, 0.01, 30900.0), NA),
                 (lambda: vd.e_single(0.01, 0.01, 2000.0), NA)],   # a run still going has not stayed below
    "rate_start": [(lambda: vd.rate_start(2.5e-4 / 3, 2.5e-4 * 3, 400.0, 30900.0), PASS),
                   (lambda: vd.rate_start(2.5e-4, 2.5e-4 * 3.01, 400.0, 30900.0), FAIL),
                   (lambda: vd.rate_start(2.5e-4 / 3.01, 2.5e-4, 400.0, 30900.0), FAIL),
                   (lambda: vd.rate_start(None, 2.5e-4, 400.0, 30900.0), NA),
                   (lambda: vd.rate_start(2.5e-4, 2.5e-4, 40.0, 2000.0), NA)],   # bins of a shorter run
    "rate_15kyr": [(lambda: vd.rate_15kyr(30900.0, 2.5e-5, 5e-5, 15100.0), PASS),
                   (lambda: vd.rate_15kyr(30900.0, 2.5e-5, 8e-5, 15100.0), FAIL),
                   (lambda: vd.rate_15kyr(300.0, 2.5e-5, 2.5e-5, 296.0), NA)],
    "m_growing": [(lambda: vd.m_growing(30900.0, 1.5), PASS), (lambda: vd.m_growing(30900.0, 1.49), FAIL),
                  (lambda: vd.m_growing(300.0, 2.0), NA)],
    "migration_disc": [(lambda: vd.migration_disc(30900.0, 0.03, 0.3), PASS),
                       (lambda: vd.migration_disc(30900.0, 0.1, 0.31), FAIL),
                       (lambda: vd.migration_disc(30900.0, 0.029, 0.1), FAIL),
                       (lambda: vd.migration_disc(300.0, 0.1, 0.1), NA)],
    "inner_disc": [(lambda: vd.inner_disc(200.0, 0.099), PASS), (lambda: vd.inner_disc(200.0, 0.1), FAIL),
                   (lambda: vd.inner_disc(10.0, 0.0), NA)],
    "capture": [(lambda: vd.capture(*_capture_series(7500.0, 30000.0)), PASS),
                (lambda: vd.capture(*_capture_series(7500.0, 12500.0)), PASS),     # held 5 kyr: decided
                (lambda: vd.capture(*_capture_series(21000.0, 30000.0)), FAIL),    # too late
                (lambda: vd.capture(*_capture_series(1e9, 30000.0)), FAIL),        # never
                (lambda: vd.capture(*_capture_series(1e9, 300.0)), NA),            # too short to say
                (lambda: vd.capture(*_capture_series(18000.0, 22000.0)), NA)],     # not held long enough yet
    "e_two": [(lambda: vd.e_two(30000.0, 0.05, 0.03), PASS), (lambda: vd.e_two(30000.0, 0.049, 0.1), FAIL),
              (lambda: vd.e_two(30000.0, 0.18, 0.029), FAIL), (lambda: vd.e_two(300.0, 0.18, 0.1), NA)],
    "two_planet_disc": [(lambda: vd.two_planet_disc(200.0, 30000.0, 0.3), PASS),
                        (lambda: vd.two_planet_disc(200.0, 30000.0, 0.8), PASS),
                        (lambda: vd.two_planet_disc(200.0, 30000.0, 0.81), FAIL),
                        (lambda: vd.two_planet_disc(200.0, 30000.0, 0.29), FAIL),
                        (lambda: vd.two_planet_disc(10.0, 30000.0, 0.56), NA),
                        (lambda: vd.two_planet_disc(200.0, 300.0, 0.56), NA)],
    "ring_nu": [(lambda: vd.ring_nu(0.9, 1.1), PASS), (lambda: vd.ring_nu(1.0, 1.11), FAIL),
                (lambda: vd.ring_nu(0.89, 1.0), FAIL), (lambda: vd.ring_nu(NAN, 1.0), FAIL),
                (lambda: vd.ring_nu(None, 1.0), NA)],
    "ring_bulk": [(lambda: vd.ring_bulk(0.0899), PASS), (lambda: vd.ring_bulk(0.09), FAIL),
                  (lambda: vd.ring_bulk(None), NA)],
}


def test_every_band_has_cases():
    assert set(CASES) == set(vd.BANDS)
    for band, cases in CASES.items():
        assert {v for _, v in cases} == {PASS, FAIL, NA}, band


@pytest.mark.parametrize("band, i", [(b, i) for b, cases in CASES.items() for i in range(len(cases))])
def test_band_verdict(band, i):
    call, expected = CASES[band][i]
    got = call()
    assert isinstance(got, vd.Verdict) and got.verdict in vd.VERDICTS
    assert got.verdict == expected, (band, i, got)
    assert isinstance(got.measured, str) and got.measured


def test_na_states_the_reason():
    assert vd.gap_depth(20.0, 0.001).measured == "run ends at 20 orbits, band at 100 orbits"
    assert vd.a_fixed(300.0, 4.5).measured == "run ends at 300 yr, band at 20000 yr"
    assert "run ends at 10 orbits" in vd.two_planet_disc(10.0, 30000.0, 0.5).measured
    # a run reaching the band's time to within the rounding of its last output is judged
    assert vd.gap_depth(99.95, 0.01).verdict == PASS


def test_gap_width():
    r = [3.0, 4.0, 5.0, 6.0, 7.0]
    assert vd.gap_width(r, [1.0, 0.5, 0.0, 0.5, 1.0]) == pytest.approx(2.0)   # crossings at 4 and 6 AU
    assert vd.gap_width(r, [1.0, 0.0, 0.0, 0.0, 1.0]) == pytest.approx(3.0)   # 3.5 to 6.5 AU
    assert vd.gap_width(r, [1.0, 0.8, 0.6, 0.8, 1.0]) == 0.0                  # no gap at 5 AU
    assert vd.gap_width(r, [0.0, 0.0, 0.0, 0.0, 0.0]) == pytest.approx(4.0)   # to the profile's ends
    assert vd.gap_width(r, [1.0, NAN, 0.0, 1.0, 1.0]) == pytest.approx(0.5)   # nan (Sigma_0 = 0): edge at 5 AU
    # only the region around 5.2 AU counts, not a second dip elsewhere
    assert vd.gap_width(r + [8.0, 9.0], [0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0]) == pytest.approx(1.0)


def test_gap_width_at_edges():
    r = [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    edges = vd.gap_width_at_edges
    # edge peaks of 1: the same crossings as gap_width at 0.5 (4 and 6 AU)
    assert edges(r, [1.0, 1.0, 0.5, 0.0, 0.5, 1.0, 1.0], 5.0) == pytest.approx(2.0)
    # the disc inside the gap drained to 0.4 of its start: gap_width at 0.5 runs to the inner end,
    # the edge-relative width halves the inner peak: crossing of 0.2 between 4 (0.3) and 5 AU (0.0)
    drained = [0.4, 0.4, 0.3, 0.0, 0.5, 1.0, 1.0]
    assert vd.gap_width(r, drained, 5.0) == pytest.approx(4.0)
    assert edges(r, drained, 5.0) == pytest.approx(6.0 - (4.0 + 1.0 / 3.0))
    # each side its own peak, within `reach` of r0 only (the 3.0 at 2 AU is outside reach 2)
    assert edges(r, [3.0, 1.0, 0.5, 0.0, 0.5, 1.0, 1.0], 5.0, reach=2.0) == pytest.approx(2.0)
    assert edges(r, [1.0, 1.0, 0.9, 0.8, 0.9, 1.0, 1.0], 5.0) == 0.0          # no gap at 5 AU
    assert math.isnan(edges(r, [NAN] * 4 + [1.0] * 3, 5.0))                  # no inner side


def test_capture_time_allows_no_excursion():
    t, ratio = _capture_series(7500.0, 30000.0)
    assert vd.capture_time(t, ratio) == 7500.0
    ratio[int(10000 / 20)] = 2.06                       # one record outside the band at 10 kyr
    assert vd.capture_time(t, ratio) == pytest.approx(10020.0)
    assert vd.capture_time(t, [2.5] * len(t)) is None
    assert vd.capture_time([0.0, 1.0], [2.0, 2.0], hold=5000.0) is None


def test_count_line():
    assert vd.count_line([PASS, FAIL, NA, PASS]) == "2 of 4 bands pass (1 n.a.)"
    assert vd.g(None) == "nan" and vd.g(math.inf) == "nan" and vd.g(0.012345) == "0.0123"
