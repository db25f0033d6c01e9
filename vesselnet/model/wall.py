"""Wall laws, given by their physical parameters, mapped onto the Standard Linear Solid.

One asymptotic-preserving solver integrates every law: it only sees the SLS triple
(E0, Einf, tau_r) of eq. (15)

    d sigma/dt = E0 d eps/dt - (sigma - Einf eps) / tau_r.

Mappings (paper section 2.2 and 3):

* ``elastic(E)``            E0 = Einf = E, tau_r = 0.  Exact: with tau_r = 0 the scheme
  returns p = F(A) at every stage (hyperbolic limit, eq. (25)).
* ``sls(E0, Einf, tau_r)``  the SLS itself.  Alternatively give the dash-pot viscosity eta
  instead of tau_r: tau_r = (E0 - Einf) eta / E0^2   (eq. (16)); or the springs
  ``sls_from_springs(E0, E1, eta)``: Einf = E0 E1/(E0 + E1), tau_r = eta/(E0 + E1).
* ``maxwell(E0, eta)``      Einf = 0 (E1 = 0), tau_r = eta/E0 (remark after eq. (29)).
* ``kelvin_voigt(E, eta)``  the diffusive limit E0 -> infinity, tau_r -> 0, eta = tau_r E0
  finite (section 3.2): E0 = ratio * E, Einf = E, tau_r from eq. (16).  The
  mapping is exact only as ratio -> infinity; the relative error of the effective wall
  viscosity is O(1/ratio).  A large ratio raises the wave speed (c ~ sqrt(E0)) and so
  shortens the hyperbolic time step: ratio = 625 is the paper's KV test.
* ``second_order(E0, Einf, eta)``  the paper's new law (eq. (29)),
  p = F(A) - ((E0 - Einf)/E0)^2 eta G(A) dq/dx: a Kelvin-Voigt law with modulus Einf and
  viscosity ((E0 - Einf)/E0)^2 eta, integrated through the same diffusive-limit mapping.
  It is a second-order (in tau_r) approximation of the SLS, valid for small tau_r and eta.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..units import KV_RATIO

# Einf may exceed E0 by this relative round-off (moduli converted between units)
MODULUS_SLACK = 1e-12


@dataclass(frozen=True)
class WallLaw:
    """SLS parameters that the solver integrates, plus the law they came from."""
    E0: object      # instantaneous Young modulus [Pa] (scalar or per-cell array)
    Einf: object    # asymptotic Young modulus [Pa]
    tau_r: object   # relaxation time [s]; 0 = elastic equilibrium
    law: str = "sls"

    @property
    def eta(self):
        """Dash-pot viscosity [Pa s] from eq. (16): eta = tau_r E0^2 / (E0 - Einf)."""
        E0, Einf, tau = (np.asarray(v, float) for v in (self.E0, self.Einf, self.tau_r))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(E0 > Einf, tau * E0**2 / np.where(E0 > Einf, E0 - Einf, 1.0), 0.0)


def _arr(name, value, law, *, positive=False, nonneg=False):
    v = np.asarray(value, float)
    bad = ~np.isfinite(v)
    if positive:
        bad |= v <= 0
    if nonneg:
        bad |= v < 0
    if np.any(bad):
        what = "> 0" if positive else ">= 0" if nonneg else "finite"
        raise ValueError(f"{law} wall: {name} must be {what}, got {name} = {float(v[bad].flat[0])!r}")
    return v


def check_sls(E0, Einf, tau_r, law="sls"):
    """Validate an SLS triple; raise ValueError naming the parameter and value."""
    E0 = _arr("E0", E0, law, positive=True)
    Einf = _arr("Einf", Einf, law, nonneg=True)
    tau_r = _arr("tau_r", tau_r, law, nonneg=True)
    E0b, Einfb = np.broadcast_arrays(E0, Einf)
    over = Einfb > E0b * (1 + MODULUS_SLACK)
    if np.any(over):
        raise ValueError(f"{law} wall: Einf must not exceed E0, got Einf = {float(Einfb[over].flat[0])!r} "
                         f"> E0 = {float(E0b[over].flat[0])!r}")
    # tau_r > 0 with Einf = E0 relaxes towards the same modulus: allowed, it is elastic
    return E0, Einf, tau_r


def elastic(E) -> WallLaw:
    """Purely elastic wall of Young modulus E [Pa] (tau_r = 0: p = F(A), eq. (25))."""
    E = _arr("E", E, "elastic", positive=True)
    return WallLaw(E, E, np.zeros_like(E), "elastic")


def sls(E0, Einf, tau_r=None, *, eta=None) -> WallLaw:
    """Standard Linear Solid: instantaneous and asymptotic moduli E0, Einf [Pa] and the
    relaxation time tau_r [s], or instead the dash-pot viscosity eta [Pa s] (eq. (16))."""
    if (tau_r is None) == (eta is None):
        raise ValueError("sls wall: give exactly one of tau_r or eta")
    if tau_r is None:
        eta = _arr("eta", eta, "sls", nonneg=True)
        E0 = _arr("E0", E0, "sls", positive=True)
        tau_r = (np.asarray(E0) - np.asarray(Einf, float)) * eta / np.asarray(E0) ** 2
    return WallLaw(*check_sls(E0, Einf, tau_r, "sls"), "sls")


def sls_from_springs(E0, E1, eta) -> WallLaw:
    """SLS from its springs E0, E1 [Pa] and dash-pot eta [Pa s]: Einf = E0 E1/(E0 + E1),
    tau_r = eta/(E0 + E1)."""
    E0 = _arr("E0", E0, "sls", positive=True)
    E1 = _arr("E1", E1, "sls", positive=True)
    eta = _arr("eta", eta, "sls", nonneg=True)
    return WallLaw(*check_sls(E0, E0 * E1 / (E0 + E1), eta / (E0 + E1), "sls"), "sls")


def maxwell(E0, eta) -> WallLaw:
    """Maxwell fluid: spring E0 [Pa] in series with dash-pot eta [Pa s] (Einf = 0)."""
    E0 = _arr("E0", E0, "maxwell", positive=True)
    eta = _arr("eta", eta, "maxwell", positive=True)
    return WallLaw(E0, np.zeros_like(E0), eta / E0, "maxwell")


def kelvin_voigt(E, eta, ratio: float = KV_RATIO) -> WallLaw:
    """Kelvin-Voigt solid E [Pa], eta [Pa s], as the diffusive limit of the SLS with
    E0 = ratio E (section 3.2; exact as ratio -> infinity)."""
    E = _arr("E", E, "kelvin_voigt", positive=True)
    eta = _arr("eta", eta, "kelvin_voigt", nonneg=True)
    if not ratio > 1:
        raise ValueError(f"kelvin_voigt wall: ratio E0/E must be > 1, got ratio = {ratio!r}")
    E0 = ratio * E
    return WallLaw(*check_sls(E0, E, (E0 - E) * eta / E0**2, "kelvin_voigt"), "kelvin_voigt")


def second_order(E0, Einf, eta, ratio: float = KV_RATIO) -> WallLaw:
    """The paper's second-order law (eq. (29)): Kelvin-Voigt with modulus Einf and
    viscosity ((E0 - Einf)/E0)^2 eta, through the same diffusive-limit mapping."""
    E0, Einf, _ = check_sls(E0, Einf, 0.0, "second_order")
    eta = _arr("eta", eta, "second_order", nonneg=True)
    eta_eff = ((E0 - Einf) / E0) ** 2 * eta
    law = kelvin_voigt(Einf, eta_eff, ratio)
    return WallLaw(law.E0, law.Einf, law.tau_r, "second_order")


# the wall laws by the names the network format gives them (wall.law)
LAWS = {"elastic": elastic, "sls": sls, "maxwell": maxwell,
        "kelvin_voigt": kelvin_voigt, "second_order": second_order}
