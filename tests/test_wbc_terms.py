"""Pinocchio terms of the whole-body QP against finite differences and the inverse dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from controller.wbc.tasks import base_frame
from controller.wbc.terms import TermsReader, compute_terms
from robots import load_robot

FRAMES = ("torso", "base")


@pytest.fixture(scope="module")
def robot():
    return load_robot("talos")


def _terms(robot, data, q, v):
    model = robot.model
    return compute_terms(
        model,
        data,
        q,
        v,
        left_sole_id=robot.left_sole_frame_id,
        right_sole_id=robot.right_sole_frame_id,
        frame_ids=(
            ("torso", model.getFrameId(robot.config.torso_frame)),
            ("base", model.getFrameId(base_frame(model))),
        ),
        total_mass_kg=robot.mass_kg,
    )


def _random_state(robot, seed):
    rng = np.random.default_rng(seed)
    model = robot.model
    q = robot.q_nominal.copy()
    q = pin.integrate(model, q, rng.normal(scale=0.3, size=model.nv))
    return q, rng.normal(size=model.nv), rng.normal(size=model.nv)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_drifts_match_finite_differences(robot, seed):
    """d/dt (J v) along (q_dot = v, v_dot = a) equals J a + Jdot v for every task quantity."""
    model, data = robot.model, robot.new_data()
    q, v, a = _random_state(robot, seed)
    t0 = _terms(robot, data, q, v)
    eps = 1e-6

    def quantities(sign):
        qs = pin.integrate(model, q, sign * eps * v + 0.5 * eps**2 * a)
        ts = _terms(robot, robot.new_data(), qs, v + sign * eps * a)
        out = {"com": ts.com_vel_w, "am": ts.angular_momentum_w}
        for name in ("left_sole", "right_sole", *FRAMES):
            fr = ts.frames[name] if name in FRAMES else getattr(ts, name)
            if fr.velocity_local is not None:
                out[name + "_local"] = fr.velocity_local
            out[name + "_lwa"] = fr.velocity_lwa
        return out

    plus, minus = quantities(1.0), quantities(-1.0)
    predicted = {
        "com": t0.com_jacobian_w @ a + t0.com_drift_w,
        "am": t0.angular_momentum_jacobian @ a + t0.angular_momentum_drift,
    }
    for name in ("left_sole", "right_sole", *FRAMES):
        fr = t0.frames[name] if name in FRAMES else getattr(t0, name)
        if fr.jacobian_local is not None:
            predicted[name + "_local"] = fr.jacobian_local @ a + fr.drift_local
        predicted[name + "_lwa"] = fr.jacobian_lwa @ a + fr.drift_classical_lwa
    for key, pred in predicted.items():
        fd = (plus[key] - minus[key]) / (2 * eps)
        np.testing.assert_allclose(fd, pred, atol=1e-4 * (1 + np.abs(pred).max()), err_msg=key)


def test_dynamics_terms_match_rnea_and_jacobians_match_velocities(robot):
    model, data = robot.model, robot.new_data()
    q, v, a = _random_state(robot, 3)
    t = _terms(robot, data, q, v)
    tau = pin.rnea(model, robot.new_data(), q, v, a)
    np.testing.assert_allclose(t.mass_matrix @ a + t.nonlinear, tau, atol=1e-8 * (1 + np.abs(tau).max()))
    np.testing.assert_allclose(t.mass_matrix, t.mass_matrix.T, atol=1e-12)
    np.testing.assert_allclose(t.com_jacobian_w @ v, t.com_vel_w, atol=1e-10)
    for fr in (t.left_sole, t.right_sole):
        np.testing.assert_allclose(fr.jacobian_local @ v, fr.velocity_local, atol=1e-10)
    for fr in (t.left_sole, t.right_sole, *(t.frames[name] for name in FRAMES)):
        np.testing.assert_allclose(fr.jacobian_lwa @ v, fr.velocity_lwa, atol=1e-10)


def test_reused_data_gives_the_terms_of_a_fresh_data(robot):
    """The hot loop reuses one ``pin.Data``: no term may accumulate across calls (Pinocchio's
    ``computeAllTerms`` alone leaves ``dhg`` accumulating; the centroidal drift must not come from it)."""
    reused = robot.model.createData()
    for seed in range(4):
        q, v, _ = _random_state(robot, seed)
        t_reused = _terms(robot, reused, q, v)
        t_fresh = _terms(robot, robot.model.createData(), q, v)
        for name in ("com_drift_w", "angular_momentum_drift", "nonlinear"):
            np.testing.assert_allclose(getattr(t_reused, name), getattr(t_fresh, name), atol=1e-9)
        for side in ("left_sole", "right_sole"):
            np.testing.assert_allclose(
                getattr(t_reused, side).drift_local, getattr(t_fresh, side).drift_local, atol=1e-9
            )


def test_reader_equals_pinocchio_getters_over_reused_calls(robot):
    """A TermsReader reused across states (its views and buffers kept) gives each frame's Pinocchio getters
    (``getFrameJacobian``, ``getFrameVelocity``, ``getFrameAcceleration``, classical acceleration): the
    same expressions, so equal to rounding (bit for bit here), and no field left from an earlier state."""
    model, data = robot.model, robot.new_data()
    frame_ids = (
        ("torso", model.getFrameId(robot.config.torso_frame)),
        ("base", model.getFrameId(base_frame(model))),
    )
    reader = TermsReader(model, data, left_sole_id=robot.left_sole_frame_id,
                         right_sole_id=robot.right_sole_frame_id, frame_ids=frame_ids,
                         total_mass_kg=robot.mass_kg)  # fmt: skip
    check = robot.new_data()
    local, lwa = pin.ReferenceFrame.LOCAL, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for seed in range(4):
        q, v, _ = _random_state(robot, seed)
        t = reader(q, v, sole_lwa=(seed % 2 == 0, True), sole_local_rates=(True, seed % 2 == 1))
        pin.computeAllTerms(model, check, q, v)
        pin.computeCentroidalMomentumTimeVariation(model, check, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, check)
        frames = [(robot.left_sole_frame_id, t.left_sole), (robot.right_sole_frame_id, t.right_sole)]
        frames += [(fid, t.frames[name]) for name, fid in frame_ids]
        for fid, fr in frames:
            expected = {
                "placement": check.oMf[fid].homogeneous,
                "jacobian_local": pin.getFrameJacobian(model, check, fid, local),
                "jacobian_lwa": pin.getFrameJacobian(model, check, fid, lwa),
                "drift_local": pin.getFrameAcceleration(model, check, fid, local).vector,
                "drift_classical_lwa": pin.getFrameClassicalAcceleration(model, check, fid, lwa).vector,
                "velocity_local": pin.getFrameVelocity(model, check, fid, local).vector,
                "velocity_lwa": pin.getFrameVelocity(model, check, fid, lwa).vector,
            }
            got = {key: getattr(fr, key) for key in expected if key != "placement"}
            got["placement"] = fr.placement_w.homogeneous
            for key, want in expected.items():
                if got[key] is None:
                    continue
                np.testing.assert_allclose(got[key], want, rtol=0, atol=1e-12 * (1 + np.abs(want).max()),
                                           err_msg=f"frame {fid} {key} seed {seed}")  # fmt: skip
        # the fields a sole was not asked for are None
        assert (t.left_sole.jacobian_lwa is None) == (seed % 2 == 1)
        assert (t.right_sole.velocity_local is None) == (seed % 2 == 0)
        for name in ("mass_matrix", "nonlinear", "com_drift_w", "angular_momentum_drift"):
            fresh = _terms(robot, robot.new_data(), q, v)
            np.testing.assert_array_equal(getattr(t, name), getattr(fresh, name))
