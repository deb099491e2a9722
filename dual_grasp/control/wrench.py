"""The measured internal wrench: F/T readings of both palms to h_p = V†·h_{l,r} (eq 9).

A UR driver reports the wrench the environment exerts on the tool, in the tool frame, about the palm
contact centre; the grasp model wants the wrench each palm exerts on the object, in F_0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dual_grasp.model.grasp import internal_wrench


@dataclass(frozen=True)
class WrenchEstimate:
    """Palm and internal wrenches estimated from one pair of F/T readings, all in F_0.

    Attributes
    ----------
    h_l, h_r : (6,) [N, N m] wrenches [f; t] the left / right palm exerts on the object, torque about
        its contact centre E_l / E_r.
    h_p : (6,) [N, N m] internal wrench [f_p; t_p] (eq 9).
    """

    h_l: np.ndarray
    h_r: np.ndarray
    h_p: np.ndarray

    def contact_loads(self, R_0l: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each palm's load in the contact frame F_l, as the friction cones take it (eqs 11-12).

        Parameters
        ----------
        R_0l : (3, 3) F_l axes in F_0 (z_l = n_l, from the left palm into the box).

        Returns
        -------
        x : (2, 3) [f_Tx, f_Ty, t_N] (N, N, N m) of the left and the right palm.
        f_n : (2,) N, pushing normal force of each palm (> 0 when pushing on the box).
        """
        f_l = R_0l.T @ self.h_l[:3]
        f_r = R_0l.T @ self.h_r[:3]
        n = R_0l[:, 2]
        # the right palm pushes along −n_l: its pushing load is the negated one (eq 10)
        x = np.array([[f_l[0], f_l[1], n @ self.h_l[3:]], [-f_r[0], -f_r[1], -(n @ self.h_r[3:])]])
        return x, np.array([f_l[2], -f_r[2]])

def palm_wrench(reading: np.ndarray, R_palm: np.ndarray) -> np.ndarray:
    """Wrench (6,) [N, N m] a palm exerts on the object in F_0 from its F/T reading.

    Parameters
    ----------
    reading : (6,) [f; t] environment on tool, tool frame, about the palm contact centre.
    R_palm : (3, 3) palm (tool) orientation in F_0.
    """
    return np.concatenate([-(R_palm @ reading[:3]), -(R_palm @ reading[3:])])


def estimate_wrench(reading_left: np.ndarray, reading_right: np.ndarray, R_l: np.ndarray, R_r: np.ndarray,
                    r_BEl: np.ndarray, r_BEr: np.ndarray) -> WrenchEstimate:
    """Palm wrenches and the internal wrench h_p = V†·h_{l,r} (eq 9) from both palms' F/T readings.

    Parameters
    ----------
    reading_left, reading_right : (6,) [N, N m] F/T readings, environment on tool, tool frame, about
        the palm contact centre.
    R_l, R_r : (3, 3) palm orientations in F_0.
    r_BEl, r_BEr : (3,) m contact centres relative to the object centre B, in F_0.

    Returns
    -------
    WrenchEstimate in F_0.
    """
    h_l = palm_wrench(reading_left, R_l)
    h_r = palm_wrench(reading_right, R_r)
    return WrenchEstimate(h_l=h_l, h_r=h_r, h_p=internal_wrench(h_l, h_r, r_BEl, r_BEr))
