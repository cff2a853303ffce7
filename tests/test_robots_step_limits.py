"""Step reach of Talos from its Pinocchio model (``robots.step_limits``): leg IK within the joint limits."""

from __future__ import annotations

import numpy as np
import pytest

from reference import StepLimits
from robots import load_robot
from robots.step_limits import _leg_dofs, _reachable, leg_reach_m, step_limits


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def test_talos_step_limits_are_derived_and_consistent(talos) -> None:
    lim = step_limits(talos)
    assert isinstance(lim, StepLimits) and "talos" in lim.source
    # a 0.25 m default step (0.4 m/s) and the 0.17 m stance fit inside; the reach is below a leg length
    assert 0.3 < lim.max_forward_m < talos.com_height_m
    # the kinematic minimum is below the no-crossing bound (the sole-overlap row keeps the feet apart)
    assert lim.min_width_m == pytest.approx(lim.sole_clearance_m)
    assert lim.min_lateral_m(0.21, 0.13, 0.0) == pytest.approx(0.13 + lim.sole_clearance_m)
    assert talos.foot_separation_m + 0.1 < lim.max_width_m < 2 * talos.com_height_m
    # the formula of the module docstring, from the reach of the legs
    fwd = min(leg_reach_m(talos, s, [1.0, 0.0]) for s in ("left", "right"))
    back = min(leg_reach_m(talos, s, [-1.0, 0.0]) for s in ("left", "right"))
    assert lim.max_forward_m == pytest.approx(2 * 0.9 * min(fwd, back), abs=1e-9)


@pytest.mark.parametrize(("side", "direction"), [("left", (1.0, 0.0)), ("right", (0.0, -1.0))])
def test_reach_is_the_edge_of_what_the_leg_ik_reaches(talos, side: str, direction: tuple) -> None:
    """Bisection to 1 mm: reachable just inside, not 5 mm beyond (flat sole, joint limits held)."""
    reach = leg_reach_m(talos, side, np.array(direction))
    data, dofs = talos.new_data(), _leg_dofs(talos, side)
    u = np.array(direction)
    assert _reachable(talos, data, side, dofs, (reach - 1e-3) * u)
    assert not _reachable(talos, data, side, dofs, (reach + 5e-3) * u)
    assert dofs.size == 6  # hip (3), knee, ankle (2)


def test_step_from_both_reaches_adds_them(talos) -> None:
    """Talos' config gives no step_limits_options; ``step_from_both_reaches``: f (forward + backward)."""
    assert talos.config.step_limits_options == ()
    lim = step_limits(talos, step_from_both_reaches=True)
    fwd = min(leg_reach_m(talos, s, [1.0, 0.0]) for s in ("left", "right"))
    back = min(leg_reach_m(talos, s, [-1.0, 0.0]) for s in ("left", "right"))
    assert lim.max_forward_m == pytest.approx(0.9 * (fwd + back), abs=1e-9) == lim.max_backward_m
    base = step_limits(talos)
    assert (lim.min_width_m, lim.max_width_m) == (base.min_width_m, base.max_width_m)


def test_pendulum_drop_is_eq3_height_difference(talos) -> None:
    """The base drop of a displaced sole is eq. 3's height at the nominal stance less the one at the new
    stance (pendulum length: the nominal CoM height), zero for no displacement, larger farther out."""
    import pinocchio as pin

    from robots.step_limits import _pendulum_drop_m

    data = talos.new_data()
    assert _pendulum_drop_m(talos, data, "left", np.zeros(2)) == pytest.approx(0.0, abs=1e-12)
    pin.framesForwardKinematics(talos.model, data, talos.q_nominal)
    r0 = (pin.centerOfMass(talos.model, data, talos.q_nominal)[:2]
          - data.oMf[talos.sole_frame_id("left")].translation[:2])
    u = np.array([0.2, 0.05])
    length = talos.com_height_m
    expected = np.sqrt(length**2 - r0 @ r0) - np.sqrt(length**2 - (r0 - u) @ (r0 - u))
    assert _pendulum_drop_m(talos, data, "left", u) == pytest.approx(expected, abs=1e-12)
    assert 0.0 < _pendulum_drop_m(talos, data, "left", np.array([0.1, 0.0])) < expected
    assert _pendulum_drop_m(talos, data, "left", np.array([length + 0.2, 0.0])) == np.inf


def test_a_lowered_base_reaches_farther_along_the_step(talos) -> None:
    """Lowering the base as eq. 3 does bends the knee less for the same sole move: the forward and backward
    reach grow, and the bisection edge holds as for the fixed base (reachable 1 mm inside, not 5 mm out)."""
    data, dofs = talos.new_data(), _leg_dofs(talos, "left")
    for direction in (np.array([1.0, 0.0]), np.array([-1.0, 0.0])):
        fixed = leg_reach_m(talos, "left", direction)
        lowered = leg_reach_m(talos, "left", direction, base_follows_pendulum=True)
        assert lowered > fixed + 0.05
        assert _reachable(talos, data, "left", dofs, (lowered - 1e-3) * direction, True)
        assert not _reachable(talos, data, "left", dofs, (lowered + 5e-3) * direction, True)


def test_icub_reach_holds_its_own_gait() -> None:
    """iCub's almost straight nominal knee reaches 6.9 cm steps at the nominal height, less than its 0.18 m
    default step (the footstep MPC then shortened every step and the walk fell); with its config's options
    (base at eq. 3 height, a step from both legs' reach) its default step and track are inside the box,
    with room for adaptation."""
    from robots.gait import default_gait

    icub = load_robot("icub")
    gait = default_gait(icub)
    fixed = step_limits(icub)
    assert fixed.max_forward_m < 0.5 * gait.step_length_m
    lim = step_limits(icub, **dict(icub.config.step_limits_options))
    assert lim.max_forward_m > gait.step_length_m + 0.05
    assert lim.min_lateral_m(2 * icub.sole_half_length_m, 2 * icub.sole_half_width_m, 0.0) < gait.step_width_m
    assert gait.step_width_m + 0.1 < lim.max_width_m < 2 * icub.com_height_m
    # the walk's footstep MPC is given this box (controller.walk.build.plan_walk with step adaptation)
    from controller.walk import WalkConfig
    from controller.walk.build import plan_walk

    planned = plan_walk(WalkConfig(robot="icub", gait=gait, step_adaptation=True), icub)
    assert planned.config.mpc.problem.step_adaptation.limits == lim
    # the 0.074 m/s side-step's inner steps are inside the box with the base never raised for an inward
    # sole, outside it with the base raised as eq. 3 says (the bent knee then ends the inward reach)
    side = plan_walk(WalkConfig(robot="icub", gait=default_gait(icub, lateral_speed_mps=0.074)), icub).plan
    y = np.array([fs.position_w[1] for fs in side.footsteps])
    inner = float(np.abs(np.diff(y)).min())
    assert 0.07 < inner < 0.08  # the 0.12 m track less the 0.043 m lateral step
    raised = step_limits(icub, base_follows_pendulum=True, step_from_both_reaches=True)
    assert lim.min_width_m < inner - 0.03 and raised.min_width_m > inner + 0.03
    assert raised.max_forward_m == lim.max_forward_m and raised.max_width_m == lim.max_width_m


def test_a_walk_fills_in_the_reach_of_a_step_adaptation_set_by_path(talos) -> None:
    """``StepAdaptation.limits`` None (what ``--set mpc.problem.step_adaptation.NAME=VALUE`` builds): the
    walk's MPC gets the robot's reach (the box ``step_limits`` derives, equal to the field) and keeps the
    fields that were set; an MPC built without a reach raises, naming the field."""
    from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, StepAdaptation
    from controller.study.fields import apply_overrides
    from controller.walk import WalkConfig
    from controller.walk.build import plan_walk
    from reference.errors import InvalidParameterError

    config = apply_overrides(WalkConfig(), {"step_adaptation": True,
                                            "mpc.problem.step_adaptation.mos_liftoff_test": "once_pushed",
                                            "mpc.problem.step_adaptation.w_footstep": 20.0})
    assert config.mpc.problem.step_adaptation.limits is None
    adapted = plan_walk(config, talos).config.mpc.problem.step_adaptation
    assert adapted.limits == step_limits(talos)
    assert (adapted.mos_liftoff_test, adapted.w_footstep) == ("once_pushed", 20.0)
    with pytest.raises(InvalidParameterError, match=r"step_adaptation\.limits"):
        Mpc(MpcConfig(problem=MpcProblemConfig(step_adaptation=StepAdaptation())))
