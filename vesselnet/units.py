"""Units and physical constants (SI throughout: m, m^2, m^3/s, Pa, kg/m^3, s).

The one place for conversion factors and default material constants; every other module
imports them from here.
"""
MMHG = 133.322387415            # 1 mmHg [Pa] (conventional millimetre of mercury)
ML_PER_S = 1e-6                 # 1 mL/s [m^3/s]
L_PER_MIN = 1e-3 / 60.0         # 1 L/min [m^3/s]
MS = 1e-3                       # 1 ms [s]
MPA = 1e6                       # 1 MPa [Pa] (the paper's tables give moduli in MPa)

RHO_BLOOD = 1060.0              # default blood density [kg/m^3] (the paper's section 5.3)
RHO_PAPER = 1050.0              # the paper's accuracy and Riemann tests (sections 5.1, 5.2),
                                # and the reference density of its dimensionless form
MU_BLOOD = 0.0                  # default blood viscosity [Pa s]: 0 turns wall friction off
GAMMA_PROFILE = 9.0             # default velocity-profile parameter (2: Poiseuille)

# Kelvin-Voigt as the diffusive limit of the SLS: E0 = KV_RATIO * E (the paper's KV test,
# section 5.1: E0 = 5e8 Pa over Einf = 8e5 Pa)
KV_RATIO = 625.0
