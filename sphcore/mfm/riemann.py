"""Riemann solvers of an isothermal gas (sound speed c) for the MFM faces: HLLC and exact.

HLLC (Toro, Spruce & Speares 1994; the isothermal form of Mignone 2007, J. Comput. Phys. 225,
1427, sect. 3, and Bouchut 2004): with the Davis wave speeds S_L = min(u_L, u_R) - c,
S_R = max(u_L, u_R) + c the intermediate state has the HLL density on both sides of the contact,

    Sigma* = (S_R Sigma_R - S_L Sigma_L - (Sigma_R u_R - Sigma_L u_L)) / (S_R - S_L),

and P* = c^2 Sigma*, the pressure at the contact (`hllc_star`; in the isothermal gas the contact
carries no pressure jump). To first order in the jumps it equals the exact solution below,
Sigma* = Sigma_mean (1 - (u_R - u_L) / (2 c)); it needs no transcendental function, so the
force loop vectorises. A constant state gives Sigma* = Sigma exactly.

The exact solver (`isothermal_star`):

Left state (Sigma_L, u_L), right state (Sigma_R, u_R), u the velocity along the face normal
(pointing from L to R). Both non-linear waves are isothermal shocks or rarefactions; the star
state Sigma* between them is the root of (Toro 2009, "Riemann Solvers and Numerical Methods for
Fluid Dynamics", sect. 4.2, with the isothermal wave curves; e.g. Balsara 1994, J. Comput. Phys.
114, 284)

    g(s) = f(s, Sigma_L) + f(s, Sigma_R) + u_R - u_L = 0,
    f(s, Sigma_K) = c ln(s / Sigma_K)                       for s <= Sigma_K  (rarefaction)
                  = c (s - Sigma_K) / sqrt(s Sigma_K)       for s >  Sigma_K  (shock),

g is increasing and concave in ln s, so Newton's iteration in x = ln s from the two-rarefaction
value s_0 = sqrt(Sigma_L Sigma_R) exp((u_L - u_R) / (2 c)) (exact when both waves are
rarefactions, s_0 <= min(Sigma_L, Sigma_R)) converges monotonically. The contact moves with
u* = (u_L + u_R)/2 + (f(s, Sigma_R) - f(s, Sigma_L))/2 and the pressure there is
P* = c^2 Sigma*: in the frame of the contact (MFM) there is no mass flux, and the momentum flux
through a face of area vector A is P* A. An isothermal gas has no vacuum state: s_0 > 0 for
any data.
"""
import math

from numba import njit

NEWTON_MAX = 30          # iterations (in practice 0-4: the start is exact for two rarefactions)
NEWTON_TOL = 1e-13       # relative change of Sigma* at which the iteration stops


@njit(inline="always", cache=True)
def wave_curve(s, sk, c):
    """(f, s df/ds) of the isothermal wave curve through the state Sigma_K = sk (module docstring)."""
    if s <= sk:
        return c * math.log(s / sk), c
    root = math.sqrt(s * sk)
    return c * (s - sk) / root, 0.5 * c * (s + sk) / root


@njit(cache=True)
def isothermal_star(sig_l, u_l, sig_r, u_r, c):
    """Sigma* and u* of the exact isothermal Riemann problem (module docstring); Sigma* is
    symmetric under (L, R, u) -> (R, L, -u) to round-off, so a pair's flux is antisymmetric."""
    du = u_r - u_l
    x = 0.5 * math.log(sig_l * sig_r) - 0.5 * du / c
    s = math.exp(x)
    if s > min(sig_l, sig_r):   # a shock on at least one side: Newton in ln s
        for _ in range(NEWTON_MAX):
            fl, dl = wave_curve(s, sig_l, c)
            fr, dr = wave_curve(s, sig_r, c)
            step = (fl + fr + du) / (dl + dr)
            x -= step
            s = math.exp(x)
            if abs(step) < NEWTON_TOL:
                break
    fl, _ = wave_curve(s, sig_l, c)
    fr, _ = wave_curve(s, sig_r, c)
    return s, 0.5 * (u_l + u_r) + 0.5 * (fr - fl)


@njit(inline="always", cache=True)
def hllc_star(sig_l, u_l, sig_r, u_r, c):
    """Sigma* of the isothermal HLLC solver (module docstring); S_R - S_L >= 2 c > 0."""
    s_l = min(u_l, u_r) - c
    s_r = max(u_l, u_r) + c
    return (s_r * sig_r - s_l * sig_l - (sig_r * u_r - sig_l * u_l)) / (s_r - s_l)
