"""Orientation of one frame (the torso, the pelvis / floating base) toward the reference heading."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from controller.wbc.tasks.base import FootContacts, PdRows, WbcTask, rotation_error_w, yaw_rotation
from reference.errors import InvalidParameterError

if TYPE_CHECKING:
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = ["OrientationTask"]


@dataclass(frozen=True, kw_only=True, eq=False, slots=True)
class OrientationTask(WbcTask):
    """Frame orientation toward ``R_ref = Rz(ref.torso_yaw)`` (roll = pitch = 0), world-aligned angular rows:

        J_ang v_dot = kp log3(R_ref R^T) - kd omega - Jdot_ang v     [rad/s^2]

    The whole-body QP keeps two of them by default: the robot config's torso frame and the frame of the
    model's root (free-flyer) joint, the pelvis.

    Attributes:
        frame: Pinocchio frame name (from the robot config or the model, never written in the controller).
        weight [(rad/s^2)^-2], kp [1/s^2], kd [1/s]: as in :class:`WbcTask`.
    """

    frame: str
    n_rows: ClassVar[int] = 3

    def __post_init__(self) -> None:
        WbcTask.__post_init__(self)  # (no zero-argument super() in a slots dataclass)
        if not isinstance(self.frame, str) or not self.frame:
            raise InvalidParameterError("OrientationTask.frame", self.frame, "a frame name")

    @property
    def frames(self) -> tuple[str, ...]:  # type: ignore[override]
        return (self.frame,)

    def rows(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> PdRows:
        frame = terms.frames[self.frame]
        return PdRows(
            frame.jacobian_lwa[3:],
            rotation_error_w(yaw_rotation(ref.torso_yaw), frame.placement_w.rotation),
            -frame.velocity_lwa[3:],
            None,
            frame.drift_classical_lwa[3:],
        )
