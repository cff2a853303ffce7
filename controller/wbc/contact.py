"""Per-foot contact state with force-bound ramps, from the planned and the measured contact.

States of one foot:

* ``STANCE``: stance-foot acceleration equality on; the load factor ramps from its value up to 1 over
  ``ramp_s`` after touchdown (force bounds ``load * [f_min, f_max]``).
* ``UNLOADING``: the plan has ended the contact (or lift-off is less than ``ramp_s`` away); still a contact,
  the load factor ramps down to 0, then the foot becomes ``SWING``.
* ``SWING``: no contact equality, zero wrench bounds, swing-foot task on. It becomes ``STANCE`` when the foot
  is measured in contact and either the plan says contact (on time or late touchdown) or the foot has been
  measured airborne since it lifted off (early touchdown). A foot planned in contact but not yet touching
  (late touchdown) stays in swing and is told to keep descending (:attr:`ContactStatus.descending`).

Durations are in seconds; the scheduler is given the control time of each tick.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from reference.errors import InvalidParameterError
from reference.validation import check_positive

__all__ = ["ContactRampPhase", "ContactStatus", "FootContactScheduler"]


class ContactRampPhase(enum.Enum):
    """Phase of one foot in the whole-body QP's force-bound ramp (not the planner's
    ``reference.ContactPhase``, a time interval of the plan)."""

    STANCE = "stance"
    UNLOADING = "unloading"
    SWING = "swing"


@dataclass(frozen=True)
class ContactStatus:
    """What the QP needs to know about one foot at one tick.

    Attributes:
        phase: the foot's phase.
        load: force-bound factor in [0, 1]: bounds are ``load * [f_min, f_max]`` [-].
        is_contact: True when the stance-foot acceleration equality is on.
        touched_down: True on the tick the foot became a contact (the anchor pose must be reset).
        descending: True when the foot is planned in contact but not touching (late touchdown).
    """

    phase: ContactRampPhase
    load: float
    is_contact: bool
    touched_down: bool
    descending: bool


class FootContactScheduler:
    """Contact phase and load ramp of one foot (see module docstring)."""

    def __init__(self, ramp_s: float, *, initially_in_contact: bool = True) -> None:
        """Args:
        ramp_s: duration of the load ramps [s].
        initially_in_contact: whether the foot starts as a fully loaded contact.
        """
        check_positive("ramp_s", ramp_s)
        self._ramp_s = float(ramp_s)
        self._phase = ContactRampPhase.STANCE if initially_in_contact else ContactRampPhase.SWING
        self._load = 1.0 if initially_in_contact else 0.0
        self._last_t_s: float | None = None
        self._airborne_since_liftoff = False
        self._needs_anchor = initially_in_contact
        self._status: ContactStatus | None = None  # the last status returned, reused while it holds

    @property
    def phase(self) -> ContactRampPhase:
        return self._phase

    def update(
        self, t_s: float, *, planned_contact: bool, measured_contact: bool, liftoff_in_s: float = math.inf
    ) -> ContactStatus:
        """Advance to control time ``t_s`` [s] and return the foot's status.

        Args:
            t_s: control time of this tick [s] (non-decreasing).
            planned_contact: the plan's contact flag.
            measured_contact: the simulator's (or sensor's) contact flag.
            liftoff_in_s: time to the planned lift-off [s]; ``inf`` if unknown.
        """
        if not math.isfinite(t_s):
            raise InvalidParameterError("t_s", t_s, "a finite time [s]")
        dt_s = 0.0 if self._last_t_s is None else max(0.0, t_s - self._last_t_s)
        self._last_t_s = float(t_s)
        rate = dt_s / self._ramp_s
        touched_down = self._needs_anchor
        self._needs_anchor = False
        descending = False

        if self._phase is ContactRampPhase.SWING:
            if not measured_contact:
                self._airborne_since_liftoff = True
            if measured_contact and (planned_contact or self._airborne_since_liftoff):
                self._phase = ContactRampPhase.STANCE
                self._load = 0.0
                touched_down = True
            elif planned_contact:
                descending = True
        elif self._phase is ContactRampPhase.STANCE:
            if not planned_contact or liftoff_in_s < self._ramp_s:
                self._phase = ContactRampPhase.UNLOADING
            else:
                self._load = min(1.0, self._load + rate)
        if self._phase is ContactRampPhase.UNLOADING:
            if planned_contact and liftoff_in_s >= self._ramp_s:
                self._phase = ContactRampPhase.STANCE  # the plan changed its mind: reload
                self._load = min(1.0, self._load + rate)
            else:
                target = min(self._load - rate, liftoff_in_s / self._ramp_s if planned_contact else 1.0)
                self._load = max(0.0, target)
                if self._load <= 0.0 and not (planned_contact and liftoff_in_s > 0.0):
                    self._phase = ContactRampPhase.SWING
                    self._airborne_since_liftoff = not measured_contact
        is_contact = self._phase is not ContactRampPhase.SWING
        load = self._load if is_contact else 0.0
        touched_down = touched_down and is_contact
        last = self._status
        if (
            last is not None
            and last.phase is self._phase
            and last.load == load
            and last.touched_down == touched_down
            and last.descending == descending
        ):
            return last  # the same status as the last tick's (frozen: sharing it is safe, and cheaper)
        self._status = status = ContactStatus(
            phase=self._phase,
            load=load,
            is_contact=is_contact,
            touched_down=touched_down,
            descending=descending,
        )
        return status
