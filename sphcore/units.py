"""Physical constants and the code unit system.

Kernels work in code units: G = 1, length = 1 AU, mass = 1 Msun, so the time unit is
sqrt(AU^3 / (G Msun)) = 1 yr / (2 pi) (to 1e-4). A circular orbit at 1 AU around 1 Msun has
period 2 pi. Conversions happen only at input (config) and output (collection, figures).
"""
import math

# CGS constants (IAU 2012 / 2015 nominal values)
G_CGS = 6.67430e-8            # cm^3 g^-1 s^-2
MSUN_G = 1.98840987e33        # g
MJUP_G = 1.89812460e30        # g  (so Mjup/Msun = 9.5458e-4)
AU_CM = 1.495978707e13        # cm
YR_S = 3.15576e7              # s  (Julian year)

# code units
LENGTH_CM = AU_CM
MASS_G = MSUN_G
TIME_S = math.sqrt(LENGTH_CM ** 3 / (G_CGS * MASS_G))   # ~5.0226e6 s
VELOCITY_CMS = LENGTH_CM / TIME_S

MJUP_MSUN = MJUP_G / MSUN_G   # Jupiter mass in code mass units

SIGMA_CGS = MASS_G / LENGTH_CM ** 2     # code surface density in g/cm^2
NU_CGS = LENGTH_CM ** 2 / TIME_S        # code kinematic viscosity in cm^2/s
YR_CODE = YR_S / TIME_S                 # one year in code time units (~6.283)


def years_to_code(t_yr):
    return t_yr * YR_CODE


def code_to_years(t):
    return t / YR_CODE


def nu_cgs_to_code(nu_cgs):
    return nu_cgs / NU_CGS


def nu_code_to_cgs(nu):
    return nu * NU_CGS


def sigma_code_to_cgs(sigma):
    return sigma * SIGMA_CGS


def seconds_to_code(t_s):
    return t_s / TIME_S


def code_to_seconds(t):
    return t * TIME_S


def orbital_period(a, m_total=1.0):
    """Keplerian period 2 pi sqrt(a^3 / (G M)) in code units (a in AU, M in Msun)."""
    return 2.0 * math.pi * math.sqrt(a ** 3 / m_total)
