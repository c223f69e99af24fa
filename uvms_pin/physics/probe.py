"""The outputs recorded with a state, computed at that state: the end-effector position
and the contact forces (eq. 11-12), on a Pinocchio data of their own."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .contact import ContactEvaluator, ContactModel, ContactState


class OutputProbe:
    """The outputs recorded with a state, computed at that state (q, zeta).

    Attributes:
        x_ee: end-effector position eta_ee1 [m], inertial axes (a live view, (3,)).
        contact: contact forces f (eq. 11) and penetrations of each plane at that state.
        f_total: (3,) the planes' forces summed [N], the force sensor's input.
    """

    def __init__(self, model: pin.Model, contacts: ContactModel, end_effector_frame: int,
                 contact_state: ContactState) -> None:
        self.model = model
        self.data = model.createData()
        self.contact = ContactEvaluator(contacts, model, self.data, contact_state)
        ee = end_effector_frame
        self._frames = sorted({ee, *contacts.frame_ids})
        self.x_ee = self.data.oMf[ee].translation
        self.f_total = np.zeros(3)

    def evaluate(self, q: np.ndarray, v: np.ndarray) -> None:
        """Refresh :attr:`x_ee` and :attr:`contact` at (q, zeta)."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        for frame in self._frames:
            pin.updateFramePlacement(model, data, frame)
        self.contact.evaluate()
        forces = self.contact.forces
        if forces.shape[0] == 1:
            np.copyto(self.f_total, forces[0])
        else:
            forces.sum(axis=0, out=self.f_total)
