"""Coulomb-friction feedforward with a flexible appendage (seed §9.3.2, Fig. 9.30-9.38)."""

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapedesign.feedforward import FrictionSystem, Trajectory, simulate_friction_system

PATH_8 = Trajectory.cosine(1 / 8)  # the seed's 8 s period (Fig. 9.32-9.37)
PATH_10 = Trajectory.cosine(1 / 10)  # and the slower 10 s one (Fig. 9.38)


@functools.cache
def _run(gain, feedforward=True, error=0.0, path=PATH_8, duration=20.0):
    system = FrictionSystem(gain=gain)
    model = system.with_model_error(error) if error else None
    return simulate_friction_system(system, path, duration, feedforward=feedforward, model=model)


def test_baseline_parameters_and_friction_level():
    s = FrictionSystem()
    assert (s.base_mass, s.appendage_mass, s.stiffness, s.damping) == (1.0, 0.5, 15.0, 0.3)
    assert math.isclose(s.coulomb_force, 0.3 * 9.81)
    assert math.isclose(s.appendage_frequency, math.sqrt(30) / (2 * math.pi))


def test_effort_magnitudes_match_fig_9_34_and_9_36():
    # The figures' axes support F_c = mu m_A g: without feedforward the effort stays within
    # +-6 for K <= 7 (Fig. 9.34); the feedforward effort lies within [-4, 6] (Fig. 9.36).
    for k in (3.0, 5.0, 7.0):
        assert 4.0 < _run(k, feedforward=False).max_effort < 6.0
    ff = _run(3.0).effort
    assert -4.0 < ff.min() < -3.5 and 3.5 < ff.max() < 6.0
    # Counting mass B's weight too (F_c = 4.41) would break both axes.
    heavy = FrictionSystem(gain=7.0, normal_force=1.5 * 9.81)
    assert simulate_friction_system(heavy, PATH_8, 20.0, feedforward=False).max_effort > 6.0
    assert simulate_friction_system(heavy, PATH_8, 20.0).effort.min() < -4.0


def test_gain_one_never_breaks_free():
    # Fig. 9.32: "for a gain of 1 the control effort is too small to overcome the friction".
    res = _run(1.0, feedforward=False)
    assert res.stuck.all()
    assert np.all(res.base_position == 0.0) and np.all(res.base_velocity == 0.0)
    assert res.max_effort < res.static_force
    assert res.events == []


def test_stick_phases_are_real():
    res = _run(3.0, feedforward=False)
    stuck = res.stuck
    assert 0.2 < res.stick_fraction < 0.7
    # Exactly at rest while stuck, and the static friction never exceeds its limit.
    assert np.all(res.base_velocity[stuck] == 0.0)
    assert np.all(np.abs(res.net_force[stuck]) <= res.static_force * (1 + 1e-9))
    assert np.allclose(res.friction_force[stuck], -res.net_force[stuck])
    # Position is constant over each stick phase.
    edges = np.flatnonzero(np.diff(stuck.astype(int)))
    for lo, hi in zip(edges[1::2] + 1, edges[2::2] + 1, strict=False):
        seg = res.base_position[lo:hi]
        assert np.ptp(seg) == 0.0
    # No chattering: a handful of phase changes, each stick phase lasting a good while.
    assert len(res.events) < 15
    times = [t for t, _ in res.events]
    assert min(np.diff(times)) > 0.5
    # Breakaway happens at the static limit (up to the output grid's resolution).
    kinds = [k for _, k in res.events]
    assert "stick" in kinds and "slip+" in kinds and "slip-" in kinds


def test_newton_holds_while_sliding():
    # Independent consistency check of the event integration: m_A dv/dt = F_net + friction.
    res = _run(5.0, feedforward=False)
    dvdt = np.gradient(res.base_velocity, res.time)
    residual = FrictionSystem().base_mass * dvdt - (res.net_force + res.friction_force)
    sliding = ~res.stuck
    # Keep away from phase changes, where the one-sided difference straddles a kink.
    safe = sliding.copy()
    safe[[0, -1]] = False  # one-sided differences there
    for t, _ in res.events:
        safe &= np.abs(res.time - t) > 0.03
    assert safe.sum() > 500
    assert np.max(np.abs(residual[safe])) < 2e-3


def _karnopp(gain, duration=20.0, dt=2e-4, period=8.0):
    """Independent fixed-step stick-slip model (Karnopp's zero-velocity band), no feedforward."""
    s = FrictionSystem(gain=gain)
    fc, fs = s.coulomb_force, s.static_force
    w = 2 * math.pi / period
    v_eps = 2 * dt * fc / s.base_mass
    xa = va = xb = vb = 0.0
    out_t, out_x, out_stuck = [], [], []
    n = round(duration / dt)
    every = round(0.01 / dt)
    for i in range(n + 1):
        t = i * dt
        r = 1.0 - math.cos(w * t)
        spring = s.stiffness * (xa - xb) + s.damping * (va - vb)
        f_net = gain * (r - xa) - spring
        stuck = abs(va) < v_eps and abs(f_net) <= fs
        if i % every == 0:
            out_t.append(t)
            out_x.append(xa)
            out_stuck.append(stuck)
        if stuck:
            va = 0.0
        else:
            direction = math.copysign(1.0, va if abs(va) >= v_eps else f_net)
            va += dt * (f_net - fc * direction) / s.base_mass
            xa += dt * va
        vb += dt * spring / s.appendage_mass
        xb += dt * vb
    return np.array(out_t), np.array(out_x), np.array(out_stuck)


@pytest.mark.parametrize("gain", [3.0, 7.0])
def test_event_model_agrees_with_karnopp(gain):
    res = _run(gain, feedforward=False)
    t, x, stuck = _karnopp(gain)
    assert np.allclose(t, res.time)
    # First-order method: about 1e-5 at this step, halving with the step.
    assert np.max(np.abs(x - res.base_position)) < 1e-4
    assert np.mean(stuck != res.stuck) < 0.005


def test_feedback_alone_improves_with_gain():
    errs = [_run(k, feedforward=False).base_rms_error for k in (3.0, 5.0, 7.0, 9.0)]
    assert all(e1 > e2 for e1, e2 in zip(errs[:-1], errs[1:], strict=True))
    assert errs[-1] > 0.2  # still poor (Fig. 9.32)


@pytest.mark.parametrize("gain", [3.0, 7.0])
def test_feedforward_tracks_much_better(gain):
    without = _run(gain, feedforward=False)
    perfect = _run(gain)
    assert perfect.base_max_error < 1e-9
    assert perfect.stick_fraction == 0.0
    assert without.base_rms_error / perfect.base_rms_error > 1e6
    # The appendage is not inverted; it lags the base by about m_B r'' / k.
    lag = 0.5 * (2 * math.pi / 8) ** 2 / 15.0
    assert 0.5 * lag < perfect.appendage_max_error < 2 * lag
    assert without.appendage_rms_error > 10 * perfect.appendage_rms_error
    # Even a 10 % model error leaves the feedforward well ahead of feedback alone.
    assert without.base_rms_error > 2.5 * _run(gain, error=0.10).base_rms_error
    # Fig. 9.36: the effort jumps by 2 F_c where the path reverses.
    jumps = np.abs(np.diff(perfect.feedforward_effort))
    assert np.isclose(jumps.max(), 2 * FrictionSystem().coulomb_force, rtol=0.05)


@pytest.mark.parametrize("path", [PATH_8, PATH_10], ids=["8s", "10s"])
def test_model_error_degrades_tracking(path):
    # Fig. 9.37 / 9.38: 5, 10, 15, 20 % errors, mass B's response.
    errs = [_run(7.0, error=e, path=path).appendage_rms_error for e in (0.0, 0.05, 0.1, 0.15, 0.2)]
    assert all(e1 < e2 for e1, e2 in zip(errs[:-1], errs[1:], strict=True))
    assert errs[4] > 0.2


def test_slower_path_suffers_more_from_the_same_errors():
    # Fig. 9.38: with the 10 s period the same model errors hurt more than with 8 s (K = 7).
    for e in (0.05, 0.1, 0.15, 0.2):
        slow = _run(7.0, error=e, path=PATH_10, duration=25.0).appendage_rms_error
        fast = _run(7.0, error=e, path=PATH_8).appendage_rms_error
        assert slow > 1.1 * fast


def test_static_ratio_makes_the_base_stick_at_reversals():
    system = FrictionSystem(gain=3.0, static_ratio=1.5)
    res = simulate_friction_system(system, PATH_8, 20.0, model=FrictionSystem(gain=3.0))
    assert res.stick_fraction > 0.0
    assert np.all(res.base_velocity[res.stuck] == 0.0)
    assert np.all(np.abs(res.net_force[res.stuck]) <= res.static_force * (1 + 1e-9))


@settings(max_examples=8, deadline=None)
@given(
    gain=st.floats(0.5, 10.0),
    error=st.floats(-0.2, 0.2),
    static_ratio=st.floats(1.0, 1.6),
    feedforward=st.booleans(),
)
def test_stick_slip_invariants(gain, error, static_ratio, feedforward):
    system = FrictionSystem(gain=gain, static_ratio=static_ratio)
    res = simulate_friction_system(
        system, PATH_8, 10.0, feedforward=feedforward, model=system.with_model_error(error)
    )
    assert res.success
    assert np.all(res.base_velocity[res.stuck] == 0.0)
    assert np.all(np.abs(res.net_force[res.stuck]) <= res.static_force * (1 + 1e-9))
    # Kinetic friction opposes the sliding velocity with exactly F_c.
    moving = np.abs(res.base_velocity) > 1e-9
    assert np.allclose(
        res.friction_force[moving], -system.coulomb_force * np.sign(res.base_velocity[moving])
    )
    kinds = [k for _, k in res.events]
    assert all(a != b for a, b in zip(kinds[:-1], kinds[1:], strict=True))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"base_mass": 0.0}, "base_mass"),
        ({"appendage_mass": -1.0}, "appendage_mass"),
        ({"stiffness": 0.0}, "stiffness"),
        ({"friction_coefficient": -0.1}, "friction_coefficient"),
        ({"static_ratio": 0.5}, "static_ratio"),
        ({"gain": float("inf")}, "gain"),
    ],
)
def test_bad_system(kwargs, name):
    with pytest.raises(ValueError, match=name):
        FrictionSystem(**kwargs)


def test_bad_simulation_arguments():
    s = FrictionSystem()
    with pytest.raises(ValueError, match="model"):
        simulate_friction_system(s, PATH_8, 1.0, model="exact")
    with pytest.raises(ValueError, match="output_step"):
        simulate_friction_system(s, PATH_8, 1.0, output_step=0.0)
    with pytest.raises(ValueError, match="duration"):
        simulate_friction_system(s, PATH_8, 0.0)
    with pytest.raises(ValueError, match="error"):
        s.with_model_error(-1.0)


def test_event_limit_is_a_status_not_an_exception():
    res = simulate_friction_system(FrictionSystem(gain=3.0), PATH_8, 20.0, feedforward=False,
                                   max_events=2)  # fmt: skip
    assert not res.success and res.status == "event-limit"
    assert len(res.events) == 2
    assert res.time[-1] < 20.0 and res.time.shape == res.base_position.shape
