"""Steady temperature field of a frozen contact network (PHYSICS.md 4c / 5),
independent of granheat's integrators.

For an imposed gradient G the grain temperatures are T_i = G.x_i + theta_i
with theta periodic; contact c from grain i to grain j (branch r_c = x_j - x_i,
nearest Lees-Edwards image) carries phi_c = -H_c (G.r_c + theta_j - theta_i).
The steady field has no net flow into any grain: L theta = b with L the
conductance Laplacian and b_i = sum_c H_c G.r_c (+ for c from i, - for c to
i). L is singular (one constant mode per connected component; isolated
grains are empty rows), but b sums to zero on every component, so grounding
one grain per component gives a symmetric positive definite system with the
same fluxes. It is solved for the three gradients G = e_x, e_y, e_z by
conjugate gradients with a Jacobi preconditioner (scipy.sparse.linalg.cg) to
a relative residual of 1e-12 (a sparse LU factorisation when CG does not
converge: exact, but its fill-in grows fast with the size of a 3D network)."""
import inspect

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import LinearOperator, cg, splu

RTOL = 1e-12
# scipy >= 1.12 names cg's relative tolerance rtol (tol is gone in 1.14); Debian 12 has 1.10
_RTOL_ARG = "rtol" if "rtol" in inspect.signature(cg).parameters else "tol"


def laplacian(n, i, j, H):
    """Conductance Laplacian (CSR, n x n) of contacts i-j with conductances H."""
    rows = np.concatenate([i, j, i, j])
    cols = np.concatenate([j, i, i, j])
    vals = np.concatenate([-H, -H, H, H])
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


def divergence(n, i, j, w):
    """Per grain: sum of w[c] over contacts leaving it (i) minus those
    arriving (j); w is (contacts, k)."""
    return np.stack([np.bincount(i, w[:, f], n) - np.bincount(j, w[:, f], n) for f in range(w.shape[1])], axis=1)


def solve_spd(A, b, rtol=RTOL):
    """A x = b for a sparse symmetric positive definite A and the columns of
    b: Jacobi-preconditioned CG, a sparse LU where it does not converge."""
    dinv = 1.0 / A.diagonal()
    M = LinearOperator(A.shape, matvec=lambda v: dinv * v.ravel(), dtype=float)
    x = np.zeros(b.shape)
    lu = None
    for f in range(b.shape[1]):
        if not np.any(b[:, f]):
            continue
        x[:, f], info = cg(A, b[:, f], atol=0.0, M=M, maxiter=20 * A.shape[0], **{_RTOL_ARG: rtol})
        if info != 0:
            if lu is None:
                lu = splu(A.tocsc())
            x[:, f] = lu.solve(b[:, f])
    return x


def solve_grounded(L, b):
    """Solve the consistent singular system L x = b (L a graph Laplacian, b
    summing to zero on each connected component) with x = 0 on one grain per
    component. Returns x and the number of components."""
    n = L.shape[0]
    ncomp, label = connected_components(L, directed=False)
    first = np.full(ncomp, n)
    np.minimum.at(first, label, np.arange(n))
    free = np.ones(n, dtype=bool)
    free[first] = False
    x = np.zeros(b.shape)
    if free.any():
        idx = np.nonzero(free)[0]
        x[idx] = solve_spd(L[idx][:, idx], b[idx])
    return x, ncomp


def steady_field(n, pairs, branch, H):
    """Steady field of the network for G = e_x, e_y, e_z (column f): theta
    (grains, 3), the contact flows phi (contacts, 3) from i to j, and the
    number of connected components."""
    i, j = pairs[:, 0], pairs[:, 1]
    H = np.asarray(H, dtype=float)
    keep = H > 0  # a zero conductance is no edge (it would join components)
    L = laplacian(n, i[keep], j[keep], H[keep])
    b = divergence(n, i, j, H[:, None] * branch)  # G_f . r_c for G = e_f is branch[:, f]
    theta, ncomp = solve_grounded(L, b)
    phi = -H[:, None] * (branch + theta[j] - theta[i])
    return theta, phi, ncomp


def steady_network_k(n, pairs, branch, H, volume):
    """k_direct of the exact steady field on a frozen network: k[:, f] = -q
    for G = e_f, q = (1/V) sum_c phi_c r_c. Returns (k, info) with info the
    relative residual of the heat balance, max over G of |net outflow of the
    grains|_2 / |b|_2 (= |L theta - b| / |b|), and the number of connected
    components."""
    i, j = pairs[:, 0], pairs[:, 1]
    H = np.asarray(H, dtype=float)
    theta, phi, ncomp = steady_field(n, pairs, branch, H)
    q = np.einsum("cf,ci->if", phi, branch) / volume  # q[:, f] for G = e_f
    res = divergence(n, i, j, phi)  # net outflow of every grain: zero in the steady state
    bn = np.sqrt((divergence(n, i, j, H[:, None] * branch) ** 2).sum(0)).max()
    info = dict(residual=float(np.sqrt((res * res).sum(0)).max() / bn) if bn > 0 else 0.0,
                components=int(ncomp))
    return -q, info
