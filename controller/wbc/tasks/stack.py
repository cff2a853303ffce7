"""The task list laid out once (row offsets, gains, weights) and its rows evaluated together every tick.

:class:`TaskStack` orders the list's rows as the assembly kernel reads them: every cost task's rows in list
order (their square-root weights repeated per row), then each sole's stance rows (:class:`ContactTask`),
with the first row of each recorded; a closed-form :class:`PostureTask` adds no rows (the kernel adds its
cost directly). :class:`RowStack` then evaluates ``b = a_ff + kp e + kd e_dot - Jdot v`` of all rows at
once: a handful of numpy calls and a compiled kernel instead of a dozen numpy calls per task.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from controller.wbc.kernels import stack_targets
from controller.wbc.tasks.base import SIDES, FootContacts, PdRows, WbcTask
from controller.wbc.tasks.posture import PostureTask
from reference.errors import InvalidParameterError

if TYPE_CHECKING:
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = ["RowStack", "TaskStack"]


class RowStack:
    """Rows of several :class:`PdRows` blocks evaluated together: ``b = a_ff + kp e + kd e_dot - Jdot v``.

    Args:
        sizes: rows of each block, in stacking order.
        kp, kd: gain of each block [1/s^2], [1/s].
        nv: number of velocity variables.
    """

    def __init__(self, sizes: tuple[int, ...], kp: tuple[float, ...], kd: tuple[float, ...], nv: int) -> None:
        self.sizes = tuple(int(k) for k in sizes)
        self.n_rows = int(sum(self.sizes))
        # b = [kp, kd, -1, 1] . [e, e_dot, Jdot v, a_ff], row by row
        self._gains = np.stack(
            (
                np.repeat(np.asarray(kp, dtype=float), self.sizes),
                np.repeat(np.asarray(kd, dtype=float), self.sizes),
                np.full(self.n_rows, -1.0),
                np.ones(self.n_rows),
            )
        )
        zeros = {k: np.zeros(k) for k in set(self.sizes)}
        self._ff_zeros = tuple(zeros[k] for k in self.sizes)  # a_ff of the blocks without one
        self.jacobian = np.zeros((self.n_rows, nv))
        self.target = np.zeros(self.n_rows)
        self._parts = np.zeros((4, self.n_rows))
        self._parts_flat = self._parts.reshape(-1)  # a view

    def evaluate(self, blocks: list[PdRows]) -> None:
        """Fill :attr:`jacobian` (n_rows, nv) and :attr:`target` (n_rows,) from one block per size."""
        jacobians, errors, rates, feedforwards, drifts = zip(*blocks, strict=True)
        np.concatenate(jacobians, out=self.jacobian)
        feedforward = [
            zero if ff is None else ff for ff, zero in zip(feedforwards, self._ff_zeros, strict=True)
        ]
        np.concatenate(errors + rates + drifts + tuple(feedforward), out=self._parts_flat)
        stack_targets(self._parts, self._gains, self.target)  # compiled: one call, not two numpy ones


class TaskStack:
    """The whole-body QP's task list, laid out once.

    Args:
        tasks: the :class:`WbcTask` list (any order): cost tasks, exactly one :class:`ContactTask` per
            sole, at most one closed-form :class:`PostureTask`.
        nv: number of velocity variables of the model.

    Attributes:
        stacked: the tasks whose rows are stacked, in row order (cost tasks, then the contact tasks).
        n_cost_rows: rows of the cost (the first rows of the stack).
        cost_sqrt_weights: (n_cost_rows,) ``sqrt(weight)`` of each cost row.
        contact_rows: (2,) int64, first stack row of the left and of the right sole's stance rows.
        posture: the closed-form posture task, or None.
        rows: the :class:`RowStack` holding this tick's ``jacobian`` and ``target``.

    Raises:
        InvalidParameterError: an entry that is not a :class:`WbcTask`, a sole with no or two contact
            tasks, a task with a wrong row count, or two closed-form postures.
    """

    def __init__(self, tasks: Sequence[WbcTask], nv: int) -> None:
        tasks = tuple(tasks)
        for task in tasks:
            if not isinstance(task, WbcTask):
                raise InvalidParameterError("tasks", task, "WbcTask instances (controller.wbc.tasks)")
        closed = [t for t in tasks if isinstance(t, PostureTask) and t.closed_form]
        if len(closed) > 1:
            raise InvalidParameterError("tasks", closed, "at most one closed-form PostureTask")
        self.posture: PostureTask | None = closed[0] if closed else None
        if self.posture is not None and self.posture.n_rows != nv - 6:
            raise InvalidParameterError(
                "PostureTask.q_nominal", self.posture.q_nominal, f"{nv - 6} actuated joint positions"
            )
        cost = [t for t in tasks if t.contact_side is None and t is not self.posture]
        contacts = []
        for side in SIDES:
            of_side = [t for t in tasks if t.contact_side == side]
            if len(of_side) != 1:
                raise InvalidParameterError(
                    "tasks", f"{len(of_side)} ContactTask(side={side!r})", "exactly one contact task per sole"
                )
            contacts.append(of_side[0])
        self.stacked: tuple[WbcTask, ...] = (*cost, *contacts)
        sizes = tuple(int(t.n_rows) for t in self.stacked)
        if any(k <= 0 for k in sizes):
            bad = next(t for t, k in zip(self.stacked, sizes, strict=True) if k <= 0)
            raise InvalidParameterError(f"{type(bad).__name__}.n_rows", bad.n_rows, "at least one row")
        starts = np.cumsum((0, *sizes))
        self.n_cost_rows = int(starts[len(cost)])
        self.cost_sqrt_weights = np.repeat(np.sqrt([float(t.weight) for t in cost]), sizes[: len(cost)])
        self.contact_rows = np.array(starts[len(cost) : len(cost) + 2], dtype=np.int64)
        self._row_methods = tuple(t.rows for t in self.stacked)
        self.rows = RowStack(sizes, tuple(t.kp for t in self.stacked), tuple(t.kd for t in self.stacked), nv)

    def evaluate(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> None:
        """Every stacked task's rows at this tick into :attr:`rows` (``jacobian``, ``target``)."""
        self.rows.evaluate([rows(terms, ref, feet) for rows in self._row_methods])
