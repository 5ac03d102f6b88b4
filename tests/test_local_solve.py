"""The exact local solve of a two-point bonded side, checked against the contact law itself.

``local_side`` enumerates the 12 cases (each point closed/open × stick/slide±) and returns the
first consistent one; with a ``hint`` it tries that case first. Whatever it returns must satisfy
the law, checked here independently from the impulses and the resulting velocities."""

import numpy as np
import pytest

from bcm.solver import local_side


def satisfies_law(q, W, x, c, mu, tol=1e-9):
    """Signorini with cohesion per point, Coulomb on the shared tangent with the shifted cone."""
    v = q + W @ x
    scale_v = np.abs(q).sum() + np.abs(W).sum() * (np.abs(x).sum() + c) + 1e-300
    scale_r = np.abs(x).sum() + c + 1e-300
    ok = True
    for i in (0, 1):
        ok &= x[i] + c >= -tol * scale_r and v[i] >= -tol * scale_v
        ok &= min(x[i] + c, v[i] / scale_v * scale_r) <= tol * scale_r  # complementarity
    lim = mu * (x[0] + x[1] + 2 * c)
    ok &= abs(x[2]) <= lim + tol * scale_r
    if abs(x[2]) < lim - tol * scale_r:  # strictly inside the cone: sticks
        ok &= abs(v[2]) <= tol * scale_v
    else:  # on the cone: slips (if at all) against the force
        ok &= v[2] * x[2] <= tol * scale_v * scale_r
    return bool(ok)


def random_side(rng):
    """A W like a bonded side's: SPD, normal rows coupled, the tangent coupled to both."""
    A = rng.normal(size=(3, 3))
    W = A @ A.T + np.diag(rng.uniform(0.2, 2.0, 3))
    q = rng.normal(size=3) * rng.choice([1e-3, 1.0, 1e3])
    return q, W, float(rng.uniform(0.0, 2.0)), float(rng.choice([0.0, 0.3, 1.0]))


def solve(q, W, c, mu, hint=-1):
    k, x0, x1, x2 = local_side(q[0], q[1], q[2], W[0, 0], W[0, 1], W[0, 2], W[1, 1], W[1, 2], W[2, 2],
                               c, mu, 0.0, 0.0, 0.0, hint)
    return k, np.array([x0, x1, x2])


def test_every_case_is_reached_and_every_answer_satisfies_the_law():
    rng = np.random.default_rng(7)
    seen = set()
    for _ in range(3000):
        q, W, c, mu = random_side(rng)
        k, x = solve(q, W, c, mu)
        if k < 0:  # degenerate fallback: not expected on these well-conditioned W
            pytest.fail(f"no consistent case for q={q}, W={W}, c={c}, mu={mu}")
        seen.add(k)
        assert satisfies_law(q, W, x, c, mu), (k, q, W, c, mu, x)
    # stick and slide+/- with both points closed, each point open, both open (then the cone is
    # a point, r_t = 0, reached as a "slide" case)
    assert {0, 1, 2, 3, 6} <= seen and seen & {9, 10, 11}


def test_a_hint_returns_a_solution_and_the_unhinted_one_when_unique():
    rng = np.random.default_rng(11)
    same = 0
    for _ in range(2000):
        q, W, c, mu = random_side(rng)
        k0, x0 = solve(q, W, c, mu)
        for hint in range(12):
            k, x = solve(q, W, c, mu, hint)
            assert k >= 0 and satisfies_law(q, W, x, c, mu), (hint, k0, k)
            if k == k0:
                # the same case is the same arithmetic: bit-identical
                assert np.array_equal(x, x0)
                same += 1
            else:
                # a second consistent case: only where the law's solution sits on a case boundary
                assert np.allclose(x, x0, rtol=1e-6, atol=1e-9 * (np.abs(x0).sum() + c)), (hint, k0, k, x, x0)
    assert same >= 0.99 * 2000 * 12
