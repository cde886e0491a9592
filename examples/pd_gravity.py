"""A PD controller with gravity compensation: pipesim run --controller examples/pd_gravity.py:PD"""
import numpy as np

from pipesim.controllers import Controller


class PD(Controller):
    """u = M(x) (kp e + kd e') + h(x at rest): PD on phi and alpha, gravity from the run's model."""

    name = "pd_gravity"

    def __init__(self, model, kp=2500.0, kd=100.0):  # model: the run's --controller-model
        self.model, self.kp, self.kd = model, np.broadcast_to(kp, 2), np.broadcast_to(kd, 2)

    def __call__(self, t, x, r):                       # x (4,), r (6,) -> (T_m, T_s) [N m]
        e = np.array([r[0] - x[0], r[3] - x[2]])       # phi and alpha errors [rad]
        e_dot = np.array([r[1] - x[1], r[4] - x[3]])
        rest = np.array([x[0], 0.0, x[2], 0.0])        # the same pose, not moving
        return self.model.mass(x) * (self.kp * e + self.kd * e_dot) + self.model.bias(rest)

    def describe(self):
        return {"controller": self.name, "kp": self.kp.tolist(), "kd": self.kd.tolist()}
