"""``panda_py.controllers.CartesianImpedance``, recording what it was told."""

from __future__ import annotations

import numpy as np

DEFAULT_Q_NULLSPACE = np.array([0.0, -0.78539816, 0.0, -2.35619449, 0.0, 1.57079633, 0.78539816])


class TorqueController:
    """Base class of the controllers (the real ones run at 1 kHz in C++)."""

    def get_time(self) -> float:
        return 0.0


class CartesianImpedance(TorqueController):
    """Holds the end-effector frame (O_T_EE) at the target; the fake arm follows at once."""

    def __init__(
        self,
        impedance: np.ndarray | None = None,
        damping_ratio: float = 1.0,
        nullspace_stiffness: float = 0.5,
        filter_coeff: float = 1.0,
    ) -> None:
        self.impedance = (
            np.diag([600.0, 600, 600, 30, 30, 30])
            if impedance is None
            else np.asarray(impedance, float)
        )
        if self.impedance.shape != (6, 6):
            raise TypeError("impedance must be a 6x6 matrix")
        self.damping_ratio = float(damping_ratio)
        self.nullspace_stiffness = float(nullspace_stiffness)
        self.filter_coeff = float(filter_coeff)
        self.target: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        #: every set_control: (position (3,), orientation xyzw (4,), q_nullspace (7,))
        self.controls: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def set_control(
        self,
        position: np.ndarray,
        orientation: np.ndarray,
        q_nullspace: np.ndarray = DEFAULT_Q_NULLSPACE,
    ) -> None:
        p, o, n = (
            np.asarray(x, float).reshape(-1).copy() for x in (position, orientation, q_nullspace)
        )
        if p.shape != (3,) or o.shape != (4,) or n.shape != (7,):
            raise TypeError("set_control(position (3,), orientation (4,) xyzw, q_nullspace (7,))")
        self.target = (p, o, n)
        self.controls.append(self.target)

    def set_impedance(self, impedance: np.ndarray) -> None:
        self.impedance = np.asarray(impedance, float)

    def set_damping_ratio(self, damping: float) -> None:
        self.damping_ratio = float(damping)

    def set_nullspace_stiffness(self, nullspace_stiffness: float) -> None:
        self.nullspace_stiffness = float(nullspace_stiffness)

    def set_filter(self, filter_coeff: float) -> None:
        self.filter_coeff = float(filter_coeff)
