"""The lumped-mass cable kernel: tension law, Jacobian, static shape against MoorPy, time accuracy."""
import copy
import dataclasses

import numpy as np
import pytest

import cable_ros2_oracle as oracle
from umpcosim.packed import interface
from umpcosim.packed.physics.cable import CableDivergence, CableModel


def model(**over):
    return CableModel.from_parameters(dict(interface.parameters(interface.CABLE), **over))


def test_internal_damping_as_fraction_of_critical():
    m = model(internal_damping=-0.8)
    assert m.ba == pytest.approx(0.8 * m.l0 * np.sqrt(m.ea * m.mu), rel=1e-12)
    assert model(internal_damping=50.0).ba == 50.0


def test_model_data_from_the_parameters_by_hand():
    """The fields the oracle reads (tests/cable_ros2_oracle.py takes a CableModel's data as
    given) against the parameters, all away from their defaults: l0 = L/n, EA = E pi d^2/4,
    BA as given in N.s, the current along X, the anchor, the coefficients each in its place."""
    m = model(length=18.0, segments=12, diameter=0.01, youngs_modulus=2.0e8, internal_damping=40.0,
              mass_per_length=0.9, water_density=1000.0, gravity=9.8, current_speed=-0.3,
              cd_normal=1.1, cd_tangential=0.05, ca_normal=0.9, ca_tangential=0.2, seabed_depth=31.0,
              **{"anchor.x": 1.5, "anchor.y": -30.0, "anchor.z": -2.0})
    assert (m.n, m.l0) == (12, pytest.approx(1.5, rel=1e-15))
    assert m.ea == pytest.approx(2.0e8 * np.pi * 0.01 ** 2 / 4, rel=1e-14)
    assert (m.ba, m.mu, m.diameter, m.rho, m.g) == (40.0, 0.9, 0.01, 1000.0, 9.8)
    np.testing.assert_array_equal(m.current, [-0.3, 0.0, 0.0])
    np.testing.assert_array_equal(m.anchor, [1.5, -30.0, -2.0])
    assert (m.cd_n, m.cd_t, m.ca_n, m.ca_t, m.seabed_depth) == (1.1, 0.05, 0.9, 0.2, 31.0)


def test_internal_damping_declares_both_readings_and_keeps_its_default():
    """internal_damping is N.s when >= 0 and a fraction of critical damping when negative, so it
    declares no unit and its description gives both readings; the default -0.8 is 0.8 of critical,
    the same BA to the bit as given in N.s (122.7 N.s, as the description says)."""
    decl = interface.by_name(interface.CABLE)["internal_damping"]
    assert decl.unit == "" and decl.start == -0.8
    assert "a value >= 0 is BA in N.s" in decl.description and "-z is z of critical" in decl.description
    m = model()
    assert m.ba == 0.8 * m.l0 * np.sqrt(m.ea * m.mu) == 122.7009262624021
    assert f"{m.ba:.1f} N.s for the default line" in decl.description
    assert model(internal_damping=m.ba).ba == m.ba


def test_tension_only_when_stretched_and_damping_also_in_slack():
    m = model(internal_damping=0.0)
    lo, vz = np.zeros(3), np.zeros(3)
    slack = np.array([0.0, 0.9 * m.l0, 0.0])
    taut = np.array([0.0, 1.01 * m.l0, 0.0])
    assert m.segment_loads(np.vstack((lo, slack)), np.vstack((vz, vz))).tension[0] == 0.0
    assert m.segment_loads(np.vstack((lo, taut)), np.vstack((vz, vz))).tension[0] == pytest.approx(m.ea * 0.01,
                                                                                                   rel=1e-12)
    md = model(internal_damping=100.0)
    v_hi = np.array([0.0, 0.5, 0.0])
    assert md.segment_loads(np.vstack((lo, slack)), np.vstack((vz, v_hi))).tension[0] == pytest.approx(
        100.0 * 0.5 / md.l0, rel=1e-12)


@pytest.mark.parametrize("along", [False, True])
def test_segment_law_by_hand(along):
    """One segment at rest, 1 % stretched, in a current across it or along it: each end node gets
    the tension EA*0.01 along the segment (toward the other node), half the wet weight, and half
    the drag, 1/2 rho d Cd_n l U^2 across or 1/2 rho pi d Cd_t l U^2 along (l the stretched
    length), written out here from the parameters (docs/physics.md section 7)."""
    p = dict(interface.parameters(interface.CABLE), current_speed=0.7)
    m = CableModel.from_parameters(p)
    length = 1.01 * m.l0
    axis = np.array([1.0, 0.0, 0.0]) if along else np.array([0.0, 0.0, 1.0])   # the current is along x
    rr = np.array([[0.0, -10.0, 0.0], [0.0, -10.0, 0.0] + length * axis])
    loads = m.segment_loads(rr, np.zeros((2, 3)))
    area = np.pi * p["diameter"] ** 2 / 4
    tension = p["youngs_modulus"] * area * 0.01
    coefficient = np.pi * p["cd_tangential"] if along else p["cd_normal"]
    drag = 0.5 * p["water_density"] * p["diameter"] * coefficient * length * 0.7 ** 2
    half_weight = 0.5 * (p["mass_per_length"] - p["water_density"] * area) * p["gravity"] * p["length"] / p["segments"]
    share = np.array([0.5 * drag, -half_weight, 0.0])
    assert loads.tension[0] == pytest.approx(tension, rel=1e-9)
    np.testing.assert_allclose(loads.tangent[0], axis, rtol=0, atol=1e-15)
    np.testing.assert_allclose(loads.force[0], tension * axis + share, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(loads.force[1], -tension * axis + share, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("given, d, l0", [({}, 0.008, 1.0),
                                           ({"length": 18.0, "segments": 12, "diameter": 0.012}, 0.012, 1.5)])
def test_seabed_contact_by_hand(given, d, l0):
    """A free node 1 cm into the seabed, sinking at 2 cm/s, gets MoorDyn's upward contact force
    kBot d l0 depth - cBot d l0 v_y (kBot 3e6 Pa/m, cBot 3e5 Pa.s/m) on top of its segment loads;
    the end nodes, prescribed, get none. The default line's segments are 1 m long, which would
    hide a dropped l0: also a line of 1.5 m segments and another diameter."""
    m = model(**given)
    assert (m.diameter, m.l0) == (d, pytest.approx(l0, rel=1e-15))
    rr = np.array([[0.0, -13.0, 0.0], [0.0, -13.0 - m.l0, 0.0], [0.0, -13.0 - 2.0 * m.l0, 0.0]])
    vv = np.array([[0.0, 0.0, 0.0], [0.0, -0.02, 0.0], [0.0, 0.0, 0.0]])
    floor = dataclasses.replace(m, seabed_depth=13.0 + m.l0 - 0.01)      # node 1 is 1 cm below it
    deep = dataclasses.replace(m, seabed_depth=1e3)
    extra = floor.segment_loads(rr, vv).force - deep.segment_loads(rr, vv).force
    expected = 3e6 * d * l0 * 0.01 - 3e5 * d * l0 * (-0.02)
    assert extra[1, 1] == pytest.approx(expected, rel=1e-9)
    extra[1, 1] = 0.0
    assert np.abs(extra).max() == 0.0


def test_compiled_end_loads_agree_with_the_node_forces():
    """The outputs' end forces (cable_ros2.end_loads, cable_ros2._end_force) against the node
    forces of the ROS2 loop (cable_ros2._segments): the force on the top node is row 0 of the net
    node forces, the force on the anchor (the last segment seen from the anchor) row n; the two sum
    the same law's terms in different orders, so they agree to rounding."""
    m = model()
    rng = np.random.default_rng(7)
    for _ in range(20):
        top = rng.normal(size=3)
        r = top + np.cumsum(rng.normal(scale=0.3, size=(m.n - 1, 3)) + [0.0, -m.l0, 0.0], axis=0)
        v, v_top = rng.normal(size=(m.n - 1, 3)), rng.normal(size=3)
        rr = np.vstack((top, r, m.anchor))
        vv = np.vstack((v_top, v, np.zeros(3)))
        f = m.node_forces(rr, vv)
        force, tension, anchor = m.fairlead_force(top, v_top, r, v)
        np.testing.assert_allclose(force, f[0], rtol=1e-12, atol=1e-9)
        assert tension == pytest.approx(np.linalg.norm(f[0]), rel=1e-12, abs=1e-9)
        np.testing.assert_allclose(anchor, f[-1], rtol=1e-12, atol=1e-9)
        shape = m.outputs(top, v_top, r, v, 21)["shape"]
        np.testing.assert_allclose(shape[0], top, rtol=0, atol=1e-12)
        np.testing.assert_allclose(shape[-1], m.anchor, rtol=0, atol=1e-12)
        np.testing.assert_allclose(shape, m.shape(top, r, 21), rtol=1e-12, atol=1e-12)


def test_acceleration_is_the_mass_matrix_solve_of_the_node_forces():
    """CableModel.acceleration (compiled) against NumPy's solve of each free node's 3x3 mass and
    added-mass matrix with the node forces, both written again in tests/cable_ros2_oracle.py; the
    added-mass coefficients away from their defaults."""
    m = model(current_speed=0.5, ca_normal=0.8, ca_tangential=0.25)
    rng = np.random.default_rng(5)
    top, vtop = np.array([0.5, -13.0, 0.2]), np.array([0.1, -0.2, 0.05])
    r = m.straight_line(top) + rng.normal(scale=0.05, size=(m.n - 1, 3))
    v = rng.normal(scale=0.2, size=r.shape)
    loads = oracle.segment_loads(m, *oracle.full(m, top, vtop, r, v))
    expected = oracle.mass_solve(m, oracle.node_tangents(loads.tangent), loads.force[1:-1])
    np.testing.assert_allclose(m.acceleration(top, vtop, r, v), expected, rtol=1e-12,
                               atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("state", ["taut", "slack", "seabed"])
def test_segment_loads_and_jacobian_equal_the_oracles(state):
    """CableModel.segment_loads (the compiled law) against the force law, the seabed contact and
    the Jacobian blocks written again in tests/cable_ros2_oracle.py: a taut line in a current, a
    slack one, and one dug into a seabed 2 m above the anchor; with top and free nodes moving."""
    m = model(current_speed=0.7, cd_tangential=0.4)
    if state == "seabed":
        m = dataclasses.replace(m, seabed_depth=31.5)
    rng = np.random.default_rng(11)
    top = np.array([0.5, -13.0, 0.2]) if state != "slack" else 0.7 * np.array([0.5, -13.0, 0.2]) + 0.3 * m.anchor
    r = m.straight_line(top) + rng.normal(scale=0.05, size=(m.n - 1, 3))
    v, vtop = rng.normal(scale=0.3, size=r.shape), np.array([0.2, -0.1, 0.3])
    rr, vv = oracle.full(m, top, vtop, r, v)
    got, want = m.segment_loads(rr, vv, jacobian=True), oracle.segment_loads(m, rr, vv, jacobian=True)
    if state == "slack":
        assert (want.tension < m.ea * 1e-6).any()
    if state == "seabed":
        assert (-m.seabed_depth - r[:, 1] > 0).any()
    scale = np.abs(want.force).max()
    np.testing.assert_allclose(got.force, want.force, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(got.tangent, want.tangent, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(got.tension, want.tension, rtol=1e-12, atol=1e-12 * np.abs(want.tension).max())
    for name in "KCD":
        a, b = getattr(got, name), getattr(want, name)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max(), err_msg=name)


def test_mass_coefficients_and_top_node_mass_by_hand():
    """The nodes' lumped masses against tests/cable_ros2_oracle.py and, at Ca_n = 0.8, Ca_t = 0.25
    (away from the defaults, so that neither factor can be dropped unseen), against the numbers:
    a free node mu l0 + 0.8 rho A l0 across, mu l0 + 0.25 rho A l0 along the line; the top node
    half of a free node's mass across."""
    m = model(ca_normal=0.8, ca_tangential=0.25)
    assert m.mass_coefficients == pytest.approx(oracle.mass_coefficients(m), rel=1e-14)
    mass, added = m.mu * m.l0, m.rho * 0.25 * np.pi * m.diameter ** 2 * m.l0
    alpha, beta = m.mass_coefficients
    assert alpha == pytest.approx(mass + 0.8 * added, rel=1e-14)
    assert alpha + beta == pytest.approx(mass + 0.25 * added, rel=1e-14)
    assert m.top_node_mass == pytest.approx(0.5 * (mass + 0.8 * added), rel=1e-14)


def _dense(diag_lo, diag_hi, off):
    """Dense free-node matrix from per-segment blocks: diagonal i = diag_lo[i] + diag_hi[i],
    (i, i+1) = off[i], (i+1, i) = off[i]^T."""
    nf = len(diag_lo)
    A = np.zeros((3 * nf, 3 * nf))
    for i in range(nf):
        A[3 * i:3 * i + 3, 3 * i:3 * i + 3] = diag_lo[i] + diag_hi[i]
        if i + 1 < nf:
            A[3 * i:3 * i + 3, 3 * i + 3:3 * i + 6] = off[i]
            A[3 * i + 3:3 * i + 6, 3 * i:3 * i + 3] = off[i].T
    return A


def _fd_jacobians(m, top, vtop, r, v, eps=1e-6):
    nf = m.n - 1

    def F(r_, v_):
        return m.node_forces(*m._full(top, vtop, r_, v_))[1:-1].reshape(-1)
    Jr, Jv = np.zeros((3 * nf, 3 * nf)), np.zeros((3 * nf, 3 * nf))
    for k in range(3 * nf):
        d = np.zeros(3 * nf)
        d[k] = eps
        d = d.reshape(nf, 3)
        Jr[:, k] = (F(r + d, v) - F(r - d, v)) / (2 * eps)
        Jv[:, k] = (F(r, v + d) - F(r, v - d)) / (2 * eps)
    return Jr, Jv


def test_jacobian_blocks_match_finite_differences():
    """dF/dv (damping and drag) exactly; dF/dr (elastic + geometric stiffness) exactly on a taut
    line when the parts deliberately left out of it (position dependence of damping and drag)
    are switched off.
    ROS2 stays second order with an approximate Jacobian, so those parts only cost efficiency."""
    rng = np.random.default_rng(2)
    top, vtop = np.array([2.0, -13.0, 0.5]), np.array([0.1, 0.0, 0.05])
    m = model(current_speed=0.5)
    r = m.straight_line(top) + rng.normal(scale=0.005, size=(m.n - 1, 3))   # 2.9 % stretched
    v = rng.normal(scale=0.2, size=r.shape)
    seg = np.linalg.norm(np.diff(m._full(top, vtop, r, v)[0], axis=0), axis=1)
    assert seg.min() > m.l0          # taut: in slack segments K keeps EA/l0 on purpose (W-method)
    _, _, _, K, C, D = m.segment_loads(*m._full(top, vtop, r, v), jacobian=True)
    _, Jv = _fd_jacobians(m, top, vtop, r, v)
    ours_v = _dense(D[:-1] - C[:-1], D[1:] - C[1:], C[1:-1] + D[1:-1])
    np.testing.assert_allclose(ours_v, Jv, atol=1e-6 * np.abs(Jv).max())

    m0 = model(current_speed=0.0, internal_damping=0.0, cd_normal=0.0, cd_tangential=0.0)
    K0 = m0.segment_loads(*m0._full(top, vtop, r, v), jacobian=True).K
    Jr, _ = _fd_jacobians(m0, top, vtop, r, v)
    ours_r = _dense(-K0[:-1], -K0[1:], K0[1:-1])
    np.testing.assert_allclose(ours_r, Jr, atol=1e-6 * np.abs(Jr).max())


def catenary_line(m, top, t_end=200.0, h=0.05):
    r = m.straight_line(top)
    v = np.zeros_like(r)
    for _ in range(int(round(t_end / h))):
        r, v, *_ = m.advance(top, np.zeros(3), r, v, h)
    return r, v


def test_static_line_matches_moorpy_catenary():
    from moorpy.Catenary import catenary
    m = model(current_speed=0.0, **{"anchor.x": 0.0, "anchor.y": -33.5, "anchor.z": 0.0})
    top = np.array([8.0, -15.0, 0.0])
    r, v = catenary_line(m, top)
    force, tension, anchor = m.fairlead_force(top, np.zeros(3), r, v)
    fAH, fAV, fBH, fBV, _info = catenary(8.0, 18.5, m.l0 * m.n, m.ea, m.wet_weight, CB=0)
    # MoorPy's fB is the force of the line on its top end point (the fairlead)
    assert force[0] == pytest.approx(fBH, rel=0.01)
    assert force[1] == pytest.approx(fBV, rel=0.01)
    assert np.linalg.norm(force) == pytest.approx(np.hypot(fBH, fBV), rel=0.01)
    assert np.abs(v).max() < 1e-3


def _surge_run(m, n_steps=1600, accel=True):
    """Fairlead oscillating in surge, 0.05 s macro steps; returns the end-of-step and mean forces."""
    top0 = np.array([0.25, -12.5, 0.0])
    r, v, dt = m.straight_line(top0), np.zeros((m.n - 1, 3)), None
    ends, means = [], []
    for k in range(n_steps):
        t = 0.05 * k
        top = top0 + [0.6 * np.sin(0.5 * t), 0, 0]
        vt = np.array([0.3 * np.cos(0.5 * t), 0, 0])
        at = np.array([-0.15 * np.sin(0.5 * t), 0, 0]) if accel else None
        r, v, mean, dt, *_ = m.advance(top, vt, r, v, 0.05, at, dt)
        t1 = t + 0.05
        ends.append(m.fairlead_force(top0 + [0.6 * np.sin(0.5 * t1), 0, 0],
                                     np.array([0.3 * np.cos(0.5 * t1), 0, 0]), r, v)[0])
        means.append(mean)
    return np.array(ends)[n_steps // 2:], np.array(means)[n_steps // 2:]


def test_time_step_convergence_with_moving_fairlead():
    """Fairlead oscillating in surge: adaptive steps at the default tolerance (0.01 N) agree with
    fixed 0.00625 s steps within 0.5 % of the force oscillation amplitude after the start-up."""
    coarse, _ = _surge_run(model(), n_steps=1200)
    fine, _ = _surge_run(model(tolerance=1e9, max_internal_step=0.00625), n_steps=1200)  # fixed fine steps
    amp = (np.ptp(fine, axis=0) / 2).max()
    err = np.linalg.norm(coarse - fine, axis=1).max()
    assert err < 0.005 * amp, (err, amp)


def test_mean_force_is_the_step_average():
    """The step-mean output is the impulse over the step divided by the step: it agrees with the
    average of the end-of-step forces of neighbouring steps (a smooth, periodic motion)."""
    ends, means = _surge_run(model(), n_steps=800)
    mid = 0.5 * (ends[1:] + ends[:-1])           # trapezoid of the step's two end forces
    amp = (np.ptp(ends, axis=0) / 2).max()
    assert np.linalg.norm(means[1:] - mid, axis=1).max() < 0.005 * amp


@pytest.mark.parametrize("tolerance", [10.0, 1.0, 0.1])
def test_adaptive_steps_honour_the_tolerance(tolerance):
    """A snap-taut macro step (the fairlead 0.5 m past the unstretched length, moving): against
    the same step at tolerance 1e-7 (internal steps at their floor h/256, converged to far below
    these errors), the step's mean fairlead force is within the tolerance and its end force within
    10 tolerances. The tolerance bounds the local error of each internal step as a force on the
    whole line; the end force is the top segment's alone, which carries up to ~6 times that
    (measured 5.1, 0.56, 0.038 N at 10, 1, 0.1 N), the mean integrates it (0.15 of it measured).
    A looser tolerance must take fewer internal steps and give a larger error."""
    top, vt = np.array([0.25, -13.0, 0.0]), np.array([0.3, 0.2, 0.0])
    r0, v0 = model().straight_line(np.array([0.25, -13.5, 0.0])), np.zeros((model().n - 1, 3))
    results = {}
    for tol in (tolerance, 10.0 * tolerance, 1e-7):
        m = model(tolerance=tol)
        _, _, mean, dt, end, internal, *_ = m.advance(top, vt, r0, v0, 0.05, None, None)
        results[tol] = (mean, end, internal)
        assert 0 < dt <= m.max_step
    mean, end, steps = results[tolerance]
    mean_ref, end_ref, _ = results[1e-7]
    err_mean, err_end = np.abs(mean - mean_ref).max(), np.abs(end - end_ref).max()
    assert err_mean <= tolerance, (err_mean, tolerance)
    assert err_end <= 10.0 * tolerance, (err_end, tolerance)
    loose_mean, loose_end, loose_steps = results[10.0 * tolerance]
    assert loose_steps < steps
    assert np.abs(loose_end - end_ref).max() > err_end


def test_divergence_is_reported_not_hidden():
    m = model()
    r = m.straight_line(np.array([0.25, -13.5, 0.0]))
    with pytest.raises(CableDivergence):
        m.advance(np.array([0.25, 30.0, 0.0]), np.zeros(3), r, np.zeros_like(r), 0.05)  # strain > 1


@pytest.mark.parametrize("segments", [10, 20, 40])
def test_shape_stations_run_fairlead_to_anchor(segments):
    m = model(segments=segments)
    top = np.array([1.0, -14.0, 0.0])
    s = m.shape(top, m.straight_line(top), 21)
    np.testing.assert_allclose(s[0], top)
    np.testing.assert_allclose(s[-1], m.anchor)
    np.testing.assert_allclose(s[10], 0.5 * (top + m.anchor), atol=1e-12)


def _states(m):
    """Free-node states that exercise each branch: taut and moving, slack, lying on the seabed."""
    rng = np.random.default_rng(3)
    taut = m.straight_line(np.array([0.25, -13.0, 0.0]))
    slack = m.straight_line(np.array([0.25, -14.5, 0.0])) + rng.normal(scale=0.05, size=taut.shape)
    seabed = taut.copy()
    assert (seabed[:, 1] < -m.seabed_depth).sum() >= 1      # the nodes next to the anchor dig in
    return [(taut, rng.normal(scale=0.2, size=taut.shape)), (slack, rng.normal(scale=0.2, size=taut.shape)),
            (seabed, np.zeros_like(taut))]


@pytest.mark.parametrize("case", range(3))
def test_compiled_step_equals_numpy_step(case):
    """cable_ros2.step (compiled, block-tridiagonal elimination) and the oracle's step
    (tests/cable_ros2_oracle.py: NumPy, SciPy's banded LU, its own force law) are the same ROS2
    step: new state, top-node impulse and error estimate agree to rounding."""
    from umpcosim.packed.physics import cable_ros2
    # the seabed 2 m above the anchor, so that the straight line digs in: a state for the contact
    # branch, from a parameter set from_parameters refuses (anchor below the seabed); the
    # added-mass coefficients and the tangential drag away from their defaults
    m = dataclasses.replace(model(ca_normal=0.8, ca_tangential=0.25, cd_tangential=0.4), seabed_depth=31.5)
    r, v = _states(m)[case]
    top, vt, at = np.array([0.25, -13.0, 0.0]), np.array([0.3, -0.1, 0.05]), np.array([0.5, 0.2, -0.1])
    for h in (0.001, 0.02, 0.05):
        rn, vn, imp, err = oracle.step(m, top, vt, r, v, h, at)
        r1, v1, imp1 = np.empty_like(r), np.empty_like(v), np.empty(3)
        status, err1 = cable_ros2.step(m.kernel_parameters, m.anchor, top, vt, at, r, v, h, r1, v1, imp1)
        assert status == cable_ros2.OK
        np.testing.assert_allclose(r1, rn, rtol=0, atol=1e-12)
        np.testing.assert_allclose(v1, vn, rtol=0, atol=1e-9 * max(1.0, np.abs(vn).max()))
        np.testing.assert_allclose(imp1, imp, rtol=1e-9, atol=1e-9 * h * max(1.0, np.abs(imp).max() / h))
        assert err1 == pytest.approx(err, rel=1e-9, abs=1e-9)


def test_compiled_advance_equals_plain_python():
    """Without numba the kernel runs as plain Python: the same numbers (checked on the
    uncompiled advance loop over one snap-taut macro step with rejected internal steps)."""
    from umpcosim.packed.physics import cable_ros2
    if not hasattr(cable_ros2.advance, "py_func"):
        pytest.skip("numba is not installed: the kernel already runs as plain Python")
    m = model(tolerance=1.0)
    r = m.straight_line(np.array([0.25, -13.5, 0.0]))
    args = (m.kernel_parameters, m.anchor, np.array([0.25, -13.0, 0.0]), np.zeros(3), np.zeros(3),
            r, np.zeros_like(r), 0.05, 0.05, 20000)
    f1, f2 = np.empty((2, 3)), np.empty((2, 3))
    s1, r1, v1, dt1, l1, c1 = cable_ros2.advance(*args, f1)
    s2, r2, v2, dt2, l2, c2 = cable_ros2.advance.py_func(*args, f2)
    assert s1 == s2 == cable_ros2.OK and dt1 < 0.05     # the snap needed shorter internal steps
    np.testing.assert_allclose(r1, r2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(f1, f2, rtol=1e-12, atol=1e-9)
    assert dt1 == pytest.approx(dt2, rel=1e-12) and l1 == pytest.approx(l2, rel=1e-14) and c1 == c2 > 1


def test_a_step_returns_its_state_and_outputs():
    """CableModel.advance gives the top node at the end of the step, its velocity and the mean
    force predicted for the next step as the FMU publishes them, to the last bit of the NumPy
    expressions (the compiled loop computes them), and the internal steps it took (the model
    itself is not changed by a step: after the first, which may fill caches of its constants)."""
    m = model()
    h = 0.05
    top, vt, at = np.array([0.25, -13.0, 0.0]), np.array([0.3, 0.2, -0.1]), np.array([0.02, -0.4, 0.05])
    r = m.straight_line(np.array([0.25, -13.5, 0.0]))
    first = m.advance(top, vt, r, np.zeros_like(r), h, at, None)
    m.outputs(first.top, first.top_v, first.r, first.v)
    before = {k: (id(x), copy.deepcopy(x)) for k, x in m.__dict__.items()}
    step = m.advance(first.top, first.top_v, first.r, first.v, h, at, first.dt)
    m.outputs(step.top, step.top_v, step.r, step.v)
    for t0, v0, st in ((top, vt, first), (first.top, first.top_v, step)):
        np.testing.assert_array_equal(st.top, t0 + h * v0 + 0.5 * h * h * at)
        np.testing.assert_array_equal(st.top_v, v0 + h * at)
        np.testing.assert_array_equal(st.force_next, 2.0 * st.force_end - st.force_mean)
        assert st.internal_steps >= 1 and 0.0 < st.dt <= m.max_step
    assert set(m.__dict__) == set(before)
    for k, x in m.__dict__.items():
        assert id(x) == before[k][0] and np.array_equal(x, before[k][1]), k
