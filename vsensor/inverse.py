"""The inverse problem: from a force and a pressure limit to an energy budget and a maximum safe speed.

The peak force and the peak pressure both grow monotonically with the penetration, so the limits
translate into penetrations ``delta_F`` (where ``F_c = F_lim``) and ``delta_P`` (where
``lambda P(delta/h) = P_lim``). The largest collision energy that keeps both is

    E* = W(min(delta_F, delta_P)) = int_0^min(delta_F, delta_P) F_c,

and, since ``1/2 mu v^2 = W(delta_max)`` for the undamped collision, the maximum safe normal speed is
``v_max = sqrt(2 E* / mu)``. If a limit lies beyond the tissue law's range, the budget stops at the
end of the range (the model cannot vouch for more): conservative.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _checks
from .contact import Contact
from .tissue import strain_at_pressure


@dataclass(frozen=True)
class EnergyBudget:
    """Largest transferable energy under both limits.

    Attributes
    ----------
    energy : float or ndarray
        ``E*`` [J].
    penetration : float or ndarray
        ``min(delta_F, delta_P)`` [m], capped at the model's range.
    binding : str or ndarray of str
        ``"force"``, ``"pressure"`` or ``"range"`` (the tissue law's range ends first).
    """

    energy: object
    penetration: object
    binding: object


def energy_budget(contact: Contact, force_limit, pressure_limit) -> EnergyBudget:
    """Energy budget ``E*`` [J] of ``contact`` for ``force_limit`` [N] and ``pressure_limit`` [Pa] (broadcast)."""
    f_lim = _checks.positive("force_limit", force_limit)
    p_lim = _checks.positive("pressure_limit", pressure_limit)
    f_lim, p_lim = np.broadcast_arrays(f_lim, p_lim)
    tab = contact.table
    d_f = tab.penetration_at_force(f_lim)
    d_p = contact.thickness * strain_at_pressure(contact.tissue.law, p_lim / contact.shape_factor)
    top = tab.max_penetration
    d = np.minimum(np.minimum(d_f, d_p), top)
    binding = np.where(d_f <= np.minimum(d_p, top), "force", np.where(d_p <= top, "pressure", "range"))
    energy = tab.energy_at(d)
    binding = str(binding) if binding.ndim == 0 else binding
    return EnergyBudget(_checks.as_result(energy), _checks.as_result(d), binding)


def max_safe_speed(contact: Contact, robot_mass, human_mass, force_limit, pressure_limit):
    """Largest normal collision speed [m/s] keeping the peak force and pressure within the limits.

    Parameters
    ----------
    contact : Contact
    robot_mass : float or ndarray
        Robot effective mass ``M_r`` [kg], > 0.
    human_mass : float or ndarray
        Body-part mass ``M_h`` [kg]; ``math.inf`` for a clamped contact.
    force_limit : float or ndarray
        Permissible peak force [N].
    pressure_limit : float or ndarray
        Permissible peak pressure [Pa].

    Returns
    -------
    float or ndarray
        ``v_max = sqrt(2 E* / mu)`` [m/s], broadcast over all inputs.
    """
    m_r = _checks.positive("robot_mass", robot_mass)
    m_h = _checks.positive("human_mass", human_mass, allow_inf=True)
    budget = np.asarray(energy_budget(contact, force_limit, pressure_limit).energy)
    mu = _checks.reduced_mass(m_r, m_h)
    return _checks.as_result(np.sqrt(2.0 * budget / mu))
