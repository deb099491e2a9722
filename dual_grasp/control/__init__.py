"""Admittance control of one palm (paper §4, eqs 9, 31-34): pure numpy, steppable, no ROS."""

from dual_grasp.control.admittance import AdmittanceController, Command, Diagnostics, Peers, State
from dual_grasp.control.gains import AdmittanceGains, gains_from_dict, load_gains

__all__ = ["AdmittanceController", "AdmittanceGains", "Command", "Diagnostics", "Peers", "State",
           "gains_from_dict", "load_gains"]
