"""Steady temperature field of a frozen contact network (PHYSICS.md 4c / 5),
independent of granheat's integrators."""
import numpy as np


def steady_network_k(n, pairs, branch, H, volume, tol=1e-10, maxiter=20000):
    """k_direct of the exact steady temperature field on a frozen contact
    network (PHYSICS.md 4c / 5), independent of granheat's integrators: for
    G = e_x, e_y, e_z solve L theta = b (L the conductance Laplacian, b_i =
    sum_c H_c G.r_c with r_c = x_j - x_i, preconditioned conjugate gradients,
    the constant mode and isolated grains are harmless: the system is
    consistent), then q = (1/V) sum_c phi_c r_c, phi_c = -H_c (G.r_c +
    theta_j - theta_i) from i to j, and k[:, f] = -q for G = e_f."""
    i, j = pairs[:, 0], pairs[:, 1]
    gr = branch  # G_f . r_c for G = e_f: column f
    diag = np.bincount(i, H, n) + np.bincount(j, H, n)
    pre = np.where(diag > 0, 1.0 / np.where(diag > 0, diag, 1.0), 0.0)

    def lap(t):
        w = H[:, None] * (t[i] - t[j])
        return np.stack([np.bincount(i, w[:, f], n) - np.bincount(j, w[:, f], n) for f in range(3)], axis=1)

    hb = H[:, None] * gr
    b = np.stack([np.bincount(i, hb[:, f], n) - np.bincount(j, hb[:, f], n) for f in range(3)], axis=1)
    th = np.zeros((n, 3))
    r = b.copy()
    z = pre[:, None] * r
    p = z.copy()
    rz = (r * z).sum(0)
    bn = np.sqrt((b * b).sum(0)).max()
    it = 0
    for it in range(maxiter):
        Ap = lap(p)
        pAp = (p * Ap).sum(0)
        al = np.where(pAp > 0, rz / np.where(pAp > 0, pAp, 1.0), 0.0)
        th += al * p
        r -= al * Ap
        if np.sqrt((r * r).sum(0)).max() <= tol * bn:
            break
        z = pre[:, None] * r
        rz_new = (r * z).sum(0)
        p = z + np.where(rz > 0, rz_new / np.where(rz > 0, rz, 1.0), 0.0) * p
        rz = rz_new
    phi = -H[:, None] * (gr + th[j] - th[i])
    q = np.einsum("cf,ci->if", phi, branch) / volume  # q[:, f] for G = e_f
    return -q, it + 1
