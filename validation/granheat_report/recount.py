"""Independent recount of the contacts of a snapshot, and k_sum (eq. 8) and
sigma (eq. 5) from it, to check granheat's measurement pipeline.

Lees-Edwards convention (README): crossing the cell in +y shifts x by
+shear_offset. The branch from grain a to grain b (a < b) is the nearest image
of x_b - x_a: first the y image (k = -round(dy / Ly), which shifts x by
k * offset), then the nearest x and z images. A contact is a positive overlap
(d_a + d_b)/2 - |r| > 0."""
import numpy as np


def recount_contacts(x, d, Lx, Ly, Lz, off):
    """Brute-force contact list with the Lees-Edwards nearest image (README
    convention): set of (i, j), i < j, and their branch vectors."""
    pairs, branches = [], []
    for a in range(len(d) - 1):
        dx = x[a + 1:] - x[a]
        k = -np.round(dx[:, 1] / Ly)
        dx[:, 0] += k * off
        dx[:, 1] += k * Ly
        dx[:, 0] -= Lx * np.round(dx[:, 0] / Lx)
        dx[:, 2] -= Lz * np.round(dx[:, 2] / Lz)
        ov = 0.5 * (d[a] + d[a + 1:]) - np.linalg.norm(dx, axis=1)
        js = np.nonzero(ov > 0)[0]
        pairs.extend((a, a + 1 + q) for q in js)
        branches.extend(dx[js])
    return pairs, np.array(branches).reshape(-1, 3)


def recount_check(s, ks):
    """Recount the contacts of snapshot group s and recompute k_sum (eq. 8,
    Hertz contact radius) and sigma (eq. 5, the file's contact forces on the
    file's branches) against the snapshot's own."""
    x = np.asarray(s["positions"][()], dtype=float)
    d = np.asarray(s["diameters"][()], dtype=float)
    Lx, Ly, Lz, off = (float(s.attrs[k]) for k in ("Lx", "Ly", "Lz", "shear_offset"))
    pairs, br = recount_contacts(x, d, Lx, Ly, Lz, off)
    filep = np.asarray(s["contacts/pairs"][()], dtype=np.int64)
    mine = set(pairs)
    theirs = set(map(tuple, filep.tolist()))
    V = Lx * Ly * Lz
    pa = np.array(pairs).reshape(-1, 2)
    dij = 2 * d[pa[:, 0]] * d[pa[:, 1]] / (d[pa[:, 0]] + d[pa[:, 1]])
    dn = 0.5 * (d[pa[:, 0]] + d[pa[:, 1]]) - np.linalg.norm(br, axis=1)
    ksum_mine = np.einsum("c,ci,cj->ij", 2 * ks * np.sqrt(dij * dn), br, br) / V
    F = np.asarray(s["contacts/normal_force"][()], dtype=float) + np.asarray(s["contacts/tangential_force"][()], dtype=float)
    sig_mine = np.einsum("ci,cj->ij", F, np.asarray(s["contacts/branch"][()], dtype=float)) / V
    ksf = np.asarray(s["k_sum"][()], dtype=float)
    sgf = np.asarray(s["sigma"][()], dtype=float)
    return dict(strain=float(s.attrs["strain"]), contacts_file=len(theirs), contacts_mine=len(mine),
                only_mine=len(mine - theirs), only_file=len(theirs - mine),
                ksum_rel=float(np.abs(ksum_mine - ksf).max() / np.abs(ksf).max()),
                sigma_rel=float(np.abs(sig_mine - sgf).max() / np.abs(sgf).max()))
