"""Independent recount of the contacts of a snapshot, and k_sum (eq. 8) and
sigma (eq. 5) from it, to check granheat's measurement pipeline.

Lees-Edwards convention (README): crossing the cell in +y shifts x by
+shear_offset. The branch from grain a to grain b (a < b) is the nearest image
of x_b - x_a: first the y image (k = -round(dy / Ly), which shifts x by
k * offset), then the nearest x and z images. A contact is a positive overlap
(d_a + d_b)/2 - |r| > 0."""
import numpy as np
from scipy.spatial import cKDTree


def nearest_image(dx, Lx, Ly, Lz, off):
    """Branch vectors dx (m, 3) mapped, in place, to their nearest
    Lees-Edwards image; returns dx."""
    k = -np.round(dx[:, 1] / Ly)
    dx[:, 0] += k * off
    dx[:, 1] += k * Ly
    dx[:, 0] -= Lx * np.round(dx[:, 0] / Lx)
    dx[:, 2] -= Lz * np.round(dx[:, 2] / Lz)
    return dx


def recount_contacts_brute(x, d, Lx, Ly, Lz, off):
    """O(N^2) reference: every pair, nearest image. Returns the list of
    (a, b), a < b, in lexicographic order, and their branch vectors."""
    pairs, branches = [], []
    for a in range(len(d) - 1):
        dx = nearest_image(x[a + 1:] - x[a], Lx, Ly, Lz, off)
        ov = 0.5 * (d[a] + d[a + 1:]) - np.linalg.norm(dx, axis=1)
        js = np.nonzero(ov > 0)[0]
        pairs.extend((a, a + 1 + q) for q in js)
        branches.extend(dx[js])
    return pairs, np.array(branches).reshape(-1, 3)


def wrap(x, Lx, Ly, Lz, off):
    """Positions moved into the primary cell along the Lees-Edwards lattice (a
    y wrap by n cells shifts x by n * offset); rounding may leave a coordinate
    a few ulps outside [0, L), which the ghost margin covers."""
    w = np.array(x, dtype=float)
    ny = np.floor(w[:, 1] / Ly)
    w[:, 1] -= ny * Ly
    w[:, 0] -= ny * off
    w[:, 0] %= Lx
    w[:, 2] %= Lz
    return w


def ghost_images(w, Lx, Ly, Lz, off, r):
    """Positions of the primary grains w (in the cell) and of their periodic
    images within r of the cell, with the index of the grain of each."""
    pos, own = w, np.arange(len(w))
    # y faces: an image through +y is shifted by +offset in x (then wrapped in x)
    lo, hi = pos[:, 1] < r, pos[:, 1] >= Ly - r
    up = pos[lo] + (off, Ly, 0.0)
    down = pos[hi] - (off, Ly, 0.0)
    pos = np.concatenate([pos, up, down])
    own = np.concatenate([own, own[lo], own[hi]])
    pos[:, 0] %= Lx
    for c, L in ((0, Lx), (2, Lz)):
        lo, hi = pos[:, c] < r, pos[:, c] >= L - r
        s = np.zeros(3)
        s[c] = L
        pos = np.concatenate([pos, pos[lo] + s, pos[hi] - s])
        own = np.concatenate([own, own[lo], own[hi]])
    return pos, own


def recount_contacts(x, d, Lx, Ly, Lz, off):
    """The contacts of recount_contacts_brute, found with a k-d tree over the
    grains and their Lees-Edwards images: candidate pairs closer than the
    largest contact distance (plus a margin), then the same nearest-image
    overlap test on the original positions, so contact set, order and branch
    vectors equal the brute force's. Needs every cell length > 2 max(d)
    (one image per pair can touch)."""
    x = np.asarray(x, dtype=float)
    d = np.asarray(d, dtype=float)
    if len(d) < 2:
        return [], np.zeros((0, 3))
    r = float(d.max()) * (1 + 1e-6) + 1e-12
    if min(Lx, Ly, Lz) <= 2 * r:
        return recount_contacts_brute(x, d, Lx, Ly, Lz, off)
    w = wrap(x, Lx, Ly, Lz, off)
    pos, own = ghost_images(w, Lx, Ly, Lz, off, r)
    near = cKDTree(w).sparse_distance_matrix(cKDTree(pos), r, output_type="ndarray")
    a, b = near["i"].astype(np.int64), own[near["j"]]
    cand = np.unique(np.stack([a[a < b], b[a < b]], axis=1), axis=0)  # lexicographic, as the brute force
    if cand.size == 0:
        return [], np.zeros((0, 3))
    ia, ib = cand[:, 0], cand[:, 1]
    dx = nearest_image(x[ib] - x[ia], Lx, Ly, Lz, off)
    ov = 0.5 * (d[ia] + d[ib]) - np.linalg.norm(dx, axis=1)
    ok = ov > 0
    return [(int(p), int(q)) for p, q in cand[ok]], dx[ok]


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
