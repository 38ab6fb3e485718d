r"""Geometry of the Couette scene: bumpy walls of glued spheres, box, initial state of the flowing spheres.

Coordinates (docs/CONTRACTS.md): x in [0, Lx), z in [0, Lz) periodic; flat walls at y = -1 and y = H + 1;
all spheres have diameter 1; glued centres at y = -0.5 (bottom) and y = H + 0.5 (top), so y = 0 is the top of
the bottom glued spheres and y = H the bottom of the top ones.

Hexagonal walls (``wall="hex"``): rows along x with centre spacing ``s = 2 sin(psi)``, row pitch
``s sqrt(3)/2`` along z, odd rows shifted by ``s/2``. The array is periodic only with an even number of rows,
so the box is fitted to the lattice: ``Lx = n_x s``, ``Lz = n_z s sqrt(3)/2`` with ``n_z`` even, choosing
``(n_x, n_z)`` nearest to the requested box (least sum of squared log-ratios). ``psi`` is then realized
exactly; the realized box is reported (``notes`` say by how much it differs from the request).
The top wall is the same lattice (same x, z).

Valid bumpiness (hexagonal array): ``pi/6 <= psi <= pi/3``.
  * ``psi >= pi/6`` <=> ``s >= 1``: glued spheres do not overlap.
  * The largest hole of a triangular array is the triangle's circumcentre, at horizontal distance
    ``s/sqrt(3)`` from three glued centres; in the plane of the glued centres it admits a sphere of diameter
    ``2 s/sqrt(3) - 1``. A flowing sphere (diameter 1) settling into a hole sits with its centre at
    ``y = -1/2 + sqrt(1 - s^2/3)``; it reaches the flat wall (centre at ``y = -1/2``) when
    ``2 s/sqrt(3) - 1 = 1``, i.e. ``s = sqrt(3)``, ``psi = pi/3``. For ``psi > pi/3`` flowing spheres drop
    through the holes onto the flat wall and are trapped between glued spheres, so the glued layer no
    longer is the bumpy boundary of the wall models. At ``psi = pi/3`` exactly (thesis case) a flowing sphere
    can just touch the flat wall at the hole centres: the flat walls (``fix wall/gran``) matter there.

Accessible volume and ``nu_bar`` (definition used in theory and DEM alike), ``nu_bar = N (pi/6) / V_acc``,
``V_acc = Lx Lz (H + 2 delta)``. The thesis counts "the extra space accessible to any flow particle in
between the wall spheres"; two exact readings are implemented (``nu_definition``):

  * ``"centre"`` (default): ``delta = delta_c``, the volume per unit wall area of *admissible centres* of a
    flowing sphere below ``y = 1/2`` (distance >= 1 from every glued centre, above the flat wall), i.e. the
    extra room the centres have between the wall spheres beyond the slab ``1/2 <= y <= H - 1/2``; so
    ``V_acc = V_centres + Lx Lz`` (the centre-accessible volume plus one diameter, as ``Lx Lz H`` is for flat
    walls). Per column the admissible centres lie above the floor ``f = max_g(-1/2 + sqrt(1 - rho_g^2))``, so
    ``delta_c = <1/2 - f>``: a continuous integrand, midpoint rule, converged to 1e-5.
    It reproduces the thesis: N = 3132, area 20 x 10, H = 18 gives 0.4504 at pi/5 (delta_c = 0.1033) and
    0.4429 at pi/3 (delta_c = 0.2561), thesis 0.45 and 0.44.
  * ``"material"``: ``delta = delta_m``, the volume per unit wall area below ``y = 0`` that flowing-sphere
    material can reach (the union M of the flowing bodies over all admissible centres; M contains the whole
    slab 0 <= y <= H, since for y >= 0 the centre (x, y + 1/2, z) is admissible). It gives 0.4476 at pi/5
    (delta_m = 0.1593) and 0.4274 at pi/3 (delta_m = 0.5925): at pi/3 material reaches the flat wall through
    every hole, which the thesis's 0.44 evidently does not count.
    Computation (exact up to quadrature): the part of M in a vertical column is one interval (raising an
    admissible centre keeps it admissible), so ``delta_m = <max(0, -y_min(x, z))>``, ``y_min`` the lowest point
    of M in the column. By the KKT conditions the lowest point belongs to a body whose centre is (i) on one
    glued sphere's exclusion sphere (the point is then on the glued surface), (ii) on the intersection circle
    of two exclusion spheres, or (iii) at a triple point (a Delaunay triangle's circumcentre raised by
    ``sqrt(1 - R^2)``). (i) and (iii) are exact, circles (ii) are sampled (``n_circle`` points); columns on a
    midpoint grid. Converged to ~1e-4 at grid 0.02; checked against Monte Carlo in the tests.
  ``Geometry`` reports the delta used (``pocket_depth``) and ``pocket_depth_centre`` always.
  Note: the box is fitted to the lattice, so its area differs from the request (pi/5: 203.5 for 20 x 10;
  pi/3: 187.1), and a given N then gives a different nu_bar than in the thesis's box; pass ``nu_bar``
  (the physical parameter) to reproduce a thesis case, N follows.

Disordered walls (``wall="disordered"``): random non-overlapping glued spheres touching the flat wall
(centres at y = -0.5 / H + 0.5), as many as the hexagonal lattice of that ``psi`` puts in the box (same
count density), in the box fitted for the hex lattice, seeded: by random sequential addition where the glued area
fraction is below 0.45 (psi >~ 0.79, e.g. pi/3: 0.30), else (pi/5: 0.656) as a hard-disk liquid, melted at area
fraction 0.45 and compressed back (MC from the lattice itself does not melt it at that density).
Their holes are random: some may be larger than the ``psi = pi/3`` hole, ``notes`` report the deepest pocket.

Initial state: sites of an FCC lattice fitted to the periodic box in ``0.5 <= y <= H - 0.5`` (occupancy 0.8
where the density allows), occupied at random, each displaced uniformly within a ball of radius
``(a_nn - 1)/2`` (never overlapping), followed by vectorized hard-sphere Monte Carlo sweeps (``mc_sweeps``) in
the whole accessible space (glued spheres as fixed obstacles, flat walls), which randomize the structure
and let centres into the wall pockets that ``nu_bar`` counts, never creating an overlap. ``init="rest"``: zero velocity;
``"linear"``: ``u_x = y/H``; ``"theory"``: sites drawn with probability proportional to ``nu(y)`` of a profile
dict ``{y, nu, u, T}`` and velocities ``u(y) e_x`` + Maxwellian of temperature ``T(y)``.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from theory.packing import NU_RCP

from .formats import SPHERE_VOLUME

__all__ = ["Geometry", "build_geometry", "hex_lattice", "hex_cell", "fit_box", "pocket_depth", "hex_pocket_depth",
           "centre_pocket_depth", "hex_centre_pocket_depth", "nu_bar_of", "layer_psi6",
           "PSI_MIN", "PSI_MAX", "NU_MAX"]

PSI_MIN = math.pi / 6.0
PSI_MAX = math.pi / 3.0
NU_MAX = NU_RCP           # random close packing: nu_bar must be below
_TOL = 1e-9


# ----------------------------------------------------------------------------------------------
# lattice and box
# ----------------------------------------------------------------------------------------------
def hex_lattice(s: float, n_x: int, n_z: int) -> np.ndarray:
    """(n_x*n_z, 2) horizontal (x, z) centres of a hexagonal array, rows along x, n_z rows (even)."""
    i, j = np.meshgrid(np.arange(n_x), np.arange(n_z), indexing="xy")
    x = (i + 0.5 * (j % 2)) * s + 0.25 * s
    z = j * s * math.sqrt(3.0) / 2.0 + 0.25 * s * math.sqrt(3.0) / 2.0
    return np.column_stack([x.ravel(), z.ravel()])


def fit_box(s: float, Lx: float, Lz: float) -> tuple[int, int]:
    """(n_x, n_z), n_z even, with n_x s and n_z s sqrt(3)/2 nearest to (Lx, Lz) in squared log-ratio."""
    pz = s * math.sqrt(3.0) / 2.0
    nx0 = Lx / s
    nz0 = Lz / pz
    cx = {max(1, math.floor(nx0)), max(1, math.ceil(nx0))}
    cz = {max(2, 2 * math.floor(nz0 / 2)), max(2, 2 * math.ceil(nz0 / 2))}
    best = min(((math.log(nx * s / Lx) ** 2 + math.log(nz * pz / Lz) ** 2, nx, nz) for nx in cx for nz in cz))
    return best[1], best[2]


# ----------------------------------------------------------------------------------------------
# pocket depth (accessible volume below y = 0 per unit area)
# ----------------------------------------------------------------------------------------------
def _images(xz: np.ndarray, Lx: float, Lz: float, margin: float) -> np.ndarray:
    rx = int(math.ceil(margin / Lx)) + 1
    rz = int(math.ceil(margin / Lz)) + 1
    sh = np.array([(a * Lx, b * Lz) for a in range(-rx, rx + 1) for b in range(-rz, rz + 1)])
    allp = (xz[None, :, :] + sh[:, None, :]).reshape(-1, 2)
    keep = ((allp[:, 0] > -margin) & (allp[:, 0] < Lx + margin) & (allp[:, 1] > -margin) & (allp[:, 1] < Lz + margin))
    return allp[keep]


def pocket_depth(xz: np.ndarray, Lx: float, Lz: float, n_grid: float = 0.01, n_circle: int = 720,
                 return_map: bool = False):
    """Accessible pocket volume per unit area below y = 0 for glued centres ``xz`` at y = -1/2 (box periodic).

    ``n_grid``: column grid spacing (midpoint rule). Returns ``delta`` (and ``(y_min map, deepest)`` if
    ``return_map``). See the module docstring for the definition and the method.
    """
    xz = np.asarray(xz, dtype=float) % np.array([Lx, Lz])
    img = _images(xz, Lx, Lz, 3.0)
    admissible = _Admissible(img, Lx, Lz)
    # candidate body centres on edges (ii) and vertices (iii), restricted to the base cell +- 0.5
    pts = _edge_centres(img, Lx, Lz, n_circle, admissible) + [_vertex_centres(img, admissible)]
    E = np.concatenate(pts) if pts else np.zeros((0, 3))
    deepest_centre = float(E[:, 1].min()) if len(E) else math.nan
    # fold candidates into the base cell (columns wrap with minimum image)
    E[:, 0] %= Lx
    E[:, 2] %= Lz
    E = E[E[:, 1] < 0.5]
    nx = max(4, int(round(Lx / n_grid)))
    nz = max(4, int(round(Lz / n_grid)))
    cols = _column_grid(Lx, Lz, nx, nz)
    ymin = _material_floor(cols, img, E, Lx, Lz, admissible)
    delta = float(np.mean(-ymin))
    if return_map:
        return delta, ymin.reshape(nx, nz), deepest_centre
    return delta


class _Admissible:
    """Whether flowing-sphere centres are admissible: at distance >= 1 from every glued centre (images ``img`` at
    y = -1/2), above the flat wall, and within 1 of the base cell (where all their neighbours are images)."""

    def __init__(self, img: np.ndarray, Lx: float, Lz: float):
        self.tree = cKDTree(np.column_stack([img[:, 0], np.full(len(img), -0.5), img[:, 1]]))
        self.Lx, self.Lz = Lx, Lz

    def __call__(self, c: np.ndarray) -> np.ndarray:
        if len(c) == 0:
            return np.zeros(0, bool)
        d, _ = self.tree.query(c, k=1)
        near_cell = (c[:, 0] > -1.0) & (c[:, 0] < self.Lx + 1.0) & (c[:, 2] > -1.0) & (c[:, 2] < self.Lz + 1.0)
        return near_cell & (d >= 1.0 - _TOL) & (c[:, 1] >= -0.5 - _TOL)


def _edge_centres(img, Lx, Lz, n_circle, admissible) -> list[np.ndarray]:
    """(ii) admissible centres sampled on the intersection circles of two glued spheres' exclusion spheres."""
    pairs = cKDTree(img).query_pairs(2.0 - 1e-12, output_type="ndarray")
    if not len(pairs):
        return []
    gi, gj = img[pairs[:, 0]], img[pairs[:, 1]]
    mid = 0.5 * (gi + gj)
    inside = ((mid[:, 0] > -1.5) & (mid[:, 0] < Lx + 1.5) & (mid[:, 1] > -1.5) & (mid[:, 1] < Lz + 1.5))
    gi, gj, mid = gi[inside], gj[inside], mid[inside]
    dd = np.linalg.norm(gj - gi, axis=1)
    r = np.sqrt(np.maximum(1.0 - 0.25 * dd ** 2, 0.0))
    u = (gj - gi) / dd[:, None]
    perp = np.column_stack([-u[:, 1], u[:, 0]])                 # horizontal, normal to the pair axis
    th = np.linspace(0.0, math.pi, n_circle // 2 + 1)          # upper half circle (y >= -0.5)
    cx = mid[:, None, 0] + r[:, None] * np.cos(th)[None, :] * perp[:, None, 0]
    cz = mid[:, None, 1] + r[:, None] * np.cos(th)[None, :] * perp[:, None, 1]
    cy = -0.5 + r[:, None] * np.sin(th)[None, :]
    c = np.column_stack([cx.ravel(), cy.ravel(), cz.ravel()])
    c = c[c[:, 1] < 0.5]
    return [c[admissible(c)]]


def _vertex_centres(img, admissible) -> np.ndarray:
    """(iii) admissible triple points: Delaunay triangles' circumcentres raised by ``sqrt(1 - R^2)``."""
    P = img[Delaunay(img).simplices]                                # (nt, 3, 2)
    ax, az = P[:, 0, 0], P[:, 0, 1]
    bx, bz = P[:, 1, 0] - ax, P[:, 1, 1] - az
    qx, qz = P[:, 2, 0] - ax, P[:, 2, 1] - az
    D = 2.0 * (bx * qz - bz * qx)
    ok = np.abs(D) > 1e-12
    ux = np.where(ok, (qz * (bx ** 2 + bz ** 2) - bz * (qx ** 2 + qz ** 2)) / np.where(ok, D, 1), 0)
    uz = np.where(ok, (bx * (qx ** 2 + qz ** 2) - qx * (bx ** 2 + bz ** 2)) / np.where(ok, D, 1), 0)
    R2 = ux ** 2 + uz ** 2
    ok &= R2 <= 1.0 + _TOL
    v = np.column_stack([ax + ux, -0.5 + np.sqrt(np.maximum(1.0 - R2, 0.0)), az + uz])[ok]
    return v[admissible(v)]


def _column_grid(Lx: float, Lz: float, nx: int, nz: int) -> np.ndarray:
    """(nx nz, 2) midpoints of a column grid over the periodic wall."""
    X, Z = np.meshgrid((np.arange(nx) + 0.5) * Lx / nx, (np.arange(nz) + 0.5) * Lz / nz, indexing="ij")
    return np.column_stack([X.ravel(), Z.ravel()])


def _material_floor(cols, img, E, Lx, Lz, admissible) -> np.ndarray:
    """Lowest point ``y_min`` of flowing-sphere material per column (columns are covered from y = 0 up)."""
    ymin = np.zeros(len(cols))
    # (i) points on a glued sphere's upper surface whose touching centre is admissible
    d, k = cKDTree(img).query(cols, k=1)
    near = d < 0.5
    g = img[k[near]]
    py = -0.5 + np.sqrt(0.25 - d[near] ** 2)
    cc = np.column_stack([2 * cols[near, 0] - g[:, 0], -0.5 + 2 * (py + 0.5), 2 * cols[near, 1] - g[:, 1]])
    okc = admissible(cc)
    idx = np.flatnonzero(near)[okc]
    ymin[idx] = np.minimum(ymin[idx], py[okc])
    # (ii)+(iii) bodies centred on edge samples and vertices
    if len(E):
        tc = cKDTree(cols, boxsize=[Lx, Lz])
        te = cKDTree(E[:, [0, 2]] % np.array([Lx, Lz]) * (1 - 1e-15), boxsize=[Lx, Lz])
        sdm = te.sparse_distance_matrix(tc, 0.5, output_type="ndarray")
        if len(sdm):
            ie, ic, rho = sdm["i"], sdm["j"], sdm["v"]
            cand = E[ie, 1] - np.sqrt(np.maximum(0.25 - rho ** 2, 0.0))
            np.minimum.at(ymin, ic, cand)
    return np.maximum(ymin, -1.0)                                    # flat wall


def centre_pocket_depth(xz: np.ndarray, Lx: float, Lz: float, n_grid: float = 0.01) -> float:
    """Volume per unit area of admissible flowing-sphere *centres* below y = 1/2 (glued centres at y = -1/2).

    Per column the admissible centres are those above the floor ``f = max_g(-1/2 + sqrt(1 - rho_g^2))``
    (``rho_g`` horizontal distance to glued centre g, terms with rho_g >= 1 absent; ``f >= -1/2``, the flat
    wall), so ``delta_c = <1/2 - f>`` over the wall (midpoint rule on a column grid, continuous integrand).
    """
    xz = np.asarray(xz, dtype=float) % np.array([Lx, Lz])
    nx = max(4, int(round(Lx / n_grid)))
    nz = max(4, int(round(Lz / n_grid)))
    cols = _column_grid(Lx, Lz, nx, nz)
    tree = cKDTree(xz, boxsize=[Lx, Lz])
    k = min(len(xz), 8)
    d, _ = tree.query(cols, k=k, distance_upper_bound=1.0)
    d = np.atleast_2d(d.T).T if k == 1 else d
    h = np.where(np.isfinite(d), np.sqrt(np.clip(1.0 - np.where(np.isfinite(d), d, 1.0) ** 2, 0.0, None)), 0.0)
    floor = -0.5 + h.max(axis=1)
    return float(np.mean(0.5 - floor))


def hex_cell(s: float) -> tuple[np.ndarray, float, float]:
    """Rectangular unit cell of the hexagonal array: 2 centres, size s x s sqrt(3)."""
    pz = s * math.sqrt(3.0) / 2.0
    return np.array([[0.25 * s, 0.25 * pz], [0.75 * s, 1.25 * pz]]), s, 2.0 * pz


@functools.lru_cache(maxsize=64)
def hex_centre_pocket_depth(psi: float, n_grid: float = 0.002) -> float:
    """``delta_c(psi)`` of the hexagonal array (unit cell). Check: pi/3 -> ~0.256, pi/5 -> ~0.103."""
    cell, a, b = hex_cell(2.0 * math.sin(psi))
    return centre_pocket_depth(cell, a, b, n_grid)


@functools.lru_cache(maxsize=64)
def hex_pocket_depth(psi: float, n_grid: float = 0.01, n_circle: int = 720) -> float:
    """Pocket depth ``delta(psi)`` of the hexagonal array (computed on its rectangular unit cell)."""
    cell, a, b = hex_cell(2.0 * math.sin(psi))
    return pocket_depth(cell, a, b, n_grid=n_grid, n_circle=n_circle)


# ----------------------------------------------------------------------------------------------
# disordered wall
# ----------------------------------------------------------------------------------------------
def _rsa_disks(n: int, Lx: float, Lz: float, rng: np.random.Generator, max_rounds: int = 20000) -> np.ndarray:
    """n non-overlapping unit-diameter disks (centre distance >= 1) in a periodic box, random sequential
    addition in vectorized batches (a candidate is accepted if it clears all accepted disks and all earlier
    candidates of its batch that were accepted)."""
    acc = np.zeros((0, 2))
    box = np.array([Lx, Lz])
    for _ in range(max_rounds):
        if len(acc) >= n:
            break
        m = max(16, 4 * (n - len(acc)))
        cand = rng.random((m, 2)) * box
        if len(acc):
            d, _ = cKDTree(acc, boxsize=box).query(cand, k=1)
            cand = cand[d >= 1.0]
        if len(cand) == 0:
            continue
        # resolve conflicts inside the batch greedily in candidate order
        tb = cKDTree(cand, boxsize=box)
        pairs = tb.query_pairs(1.0, output_type="ndarray")
        keep = np.ones(len(cand), bool)
        if len(pairs):
            pairs = np.sort(pairs, axis=1)
            order = np.argsort(pairs[:, 1], kind="stable")
            pairs = pairs[order]
            # a candidate is rejected if any lower-index candidate it touches is kept
            for a, b in pairs:          # conflicts are few per batch
                if keep[a] and keep[b]:
                    keep[b] = False
        acc = np.concatenate([acc, cand[keep][: n - len(acc)]])
    if len(acc) < n:
        raise ValueError(f"could not place {n} glued spheres in a {Lx:.3f} x {Lz:.3f} wall by random sequential "
                         f"addition (density too high for a disordered layer)")
    return acc


class _Checkerboard:
    """Independent sets of a cell grid for vectorized hard-particle Monte Carlo (cells >= 1 + 2 step_max).

    Pass ``par`` of a sweep selects the cells whose index has parity bit ``k`` of ``par`` along axis ``k``,
    and one random particle per such cell: moved particles then sit two cells apart and cannot meet. Along a
    periodic axis with an odd cell count the last cell would neighbour cell 0 across the period: it is skipped.
    """

    def __init__(self, n_cells: tuple[int, ...], periodic: tuple[bool, ...]):
        self.n_cells, self.periodic = n_cells, periodic
        self.passes = 2 ** len(n_cells)

    def movers(self, cells: tuple[np.ndarray, ...], par: int, rng: np.random.Generator) -> np.ndarray:
        """Indices of the particles to move in pass ``par`` (``cells``: each particle's cell index per axis)."""
        sel = np.ones(cells[0].shape, bool)
        for k, (c, n, per) in enumerate(zip(cells, self.n_cells, self.periodic)):
            sel &= (c % 2) == ((par >> k) & 1)
            if per and n % 2:
                sel &= c < n - 1
        idx = np.flatnonzero(sel)
        if len(idx) == 0:
            return idx
        idx = idx[rng.permutation(len(idx))]
        key = cells[0][idx]
        for c, n in zip(cells[1:], self.n_cells[1:]):
            key = key * n + c[idx]
        _, first = np.unique(key, return_index=True)
        return idx[first]

    @staticmethod
    def clear(points: np.ndarray, new: np.ndarray, mv: np.ndarray, box: np.ndarray, diameter: float = 1.0) -> np.ndarray:
        """Whether each proposed centre ``new[i]`` (of particle ``mv[i]`` among ``points``) keeps a distance
        >= ``diameter`` (default one sphere diameter) from every other point (periodic ``box``)."""
        dd, kk = cKDTree(points, boxsize=box).query(new, k=2)
        other = np.where(kk[:, 0] == mv, dd[:, 1], dd[:, 0])
        return other >= diameter


def _mc_disks(xz: np.ndarray, Lx: float, Lz: float, sweeps: int, step: float, rng: np.random.Generator,
              diameter: float = 1.0) -> np.ndarray:
    """Hard-disk Monte Carlo (disks of ``diameter``) in a periodic box on a :class:`_Checkerboard` (4 passes a
    sweep); never creates an overlap."""
    pos = xz.copy()
    box = np.array([Lx, Lz])
    cell = diameter + 2.0 * step
    ncx, ncz = int(Lx // cell), int(Lz // cell)
    if ncx < 2 or ncz < 2:
        raise ValueError(f"box {Lx:.3f} x {Lz:.3f} too small for a disordered wall")
    board = _Checkerboard((ncx, ncz), (True, True))
    for _ in range(sweeps):
        for par in range(board.passes):
            ix = np.minimum((pos[:, 0] / (Lx / ncx)).astype(int), ncx - 1)
            iz = np.minimum((pos[:, 1] / (Lz / ncz)).astype(int), ncz - 1)
            mv = board.movers((ix, iz), par, rng)
            if len(mv) == 0:
                continue
            ang = rng.random(len(mv)) * 2 * math.pi
            r = step * np.sqrt(rng.random(len(mv)))
            new = (pos[mv] + np.column_stack([r * np.cos(ang), r * np.sin(ang)])) % box
            ok = board.clear(pos, new, mv, box, diameter)
            pos[mv[ok]] = new[ok]
    return pos


def _push_apart(xz: np.ndarray, Lx: float, Lz: float, diameter: float, it_max: int = 5000) -> np.ndarray:
    """Remove every overlap of disks of ``diameter`` (periodic box): each pair closer than ``diameter`` is pushed
    apart along its line of centres by a quarter of (its overlap + 1e-3), repeated until no pair is closer; far
    below jamming (area fraction < 0.7 against 0.84) this converges in a few hundred passes.  ValueError if not."""
    pos = xz.copy()
    box = np.array([Lx, Lz])
    for _ in range(it_max):
        pr = cKDTree(pos, boxsize=box).query_pairs(diameter, output_type="ndarray")
        if len(pr) == 0:
            return pos
        v = pos[pr[:, 1]] - pos[pr[:, 0]]
        v -= box * np.round(v / box)
        r = np.linalg.norm(v, axis=1)
        o = (0.25 * (diameter + 1e-3 - r) / r)[:, None] * v
        dp = np.zeros_like(pos)
        np.add.at(dp, pr[:, 1], o)
        np.add.at(dp, pr[:, 0], -o)
        pos = (pos + dp) % box
    raise ValueError(f"could not remove the overlaps of a disordered wall layer ({len(pr)} pairs left)")


#: area fraction at which a dense disordered layer is melted before it is compressed to its own density
_PHI_MELT = 0.45


def _compressed_liquid_layer(xz_hex: np.ndarray, Lx: float, Lz: float, rng: np.random.Generator,
                             melt_sweeps: int = 200, stages: int = 10, stage_sweeps: int = 10,
                             final_sweeps: int = 300) -> np.ndarray:
    """A hard-disk liquid layer at the lattice's count: the lattice's disks shrunk to area fraction 0.45 (a liquid
    far from 2-D freezing, ~0.70) and melted by hard-disk MC, then grown back to diameter 1 in ``stages`` steps
    (overlaps pushed apart, MC at each diameter) and equilibrated at diameter 1.  Hard-disk MC started from the
    lattice itself does not melt it at the pi/5 density (area fraction 0.656): after 150 sweeps the layer kept
    its orientation, global |psi_6| ~ 0.7 (lattice 1, an uncorrelated layer of 54 disks ~ 0.14)."""
    n = len(xz_hex)
    A = Lx * Lz
    sig0 = math.sqrt(_PHI_MELT * 4.0 * A / (n * math.pi))
    gap = lambda d: max(0.02, min(0.3, 0.9 * (1.0 / math.sqrt(n / A) - d)))  # noqa: E731  (MC step)
    pos = _mc_disks(xz_hex % np.array([Lx, Lz]), Lx, Lz, melt_sweeps, gap(sig0), rng, sig0)
    for d in np.linspace(sig0, 1.0, stages + 1)[1:]:
        pos = _push_apart(pos, Lx, Lz, float(d))
        pos = _mc_disks(pos, Lx, Lz, stage_sweeps, gap(float(d)), rng, float(d))
    return _mc_disks(pos, Lx, Lz, final_sweeps, gap(1.0), rng, 1.0)


def _disordered_layer(xz_hex: np.ndarray, Lx: float, Lz: float, rng: np.random.Generator) -> np.ndarray:
    """Random layer with the count of the hexagonal one: RSA below area fraction 0.45 (RSA jams at 0.547), else a
    compressed hard-disk liquid (:func:`_compressed_liquid_layer`; 2-D disks freeze near area fraction 0.70:
    above 0.68 -> ValueError)."""
    n = len(xz_hex)
    phi = n * math.pi / 4.0 / (Lx * Lz)
    if phi > 0.68:
        raise ValueError(f"psi too small for a disordered wall: glued area fraction {phi:.3f} > 0.68 (a random "
                         f"layer of hard disks crystallizes above ~0.70); use psi >= ~0.60 or wall='hex'")
    if phi < _PHI_MELT:
        return _rsa_disks(n, Lx, Lz, rng)
    return _compressed_liquid_layer(xz_hex, Lx, Lz, rng)


# ----------------------------------------------------------------------------------------------
# initial state of the flow
# ----------------------------------------------------------------------------------------------
def _fcc_sites(Lx: float, Lz: float, ylo: float, yhi: float, a: float) -> tuple[np.ndarray, float]:
    """FCC sites (half-cell grid, i+j+k even) periodic in x, z, in ylo <= y <= yhi; conventional cell >= a."""
    nx = max(1, int(math.floor(Lx / a)))
    nz = max(1, int(math.floor(Lz / a)))
    hx, hz = Lx / (2 * nx), Lz / (2 * nz)
    ny = max(0, int(math.floor((yhi - ylo) / (a / 2))))
    hy = (yhi - ylo) / ny if ny > 0 else 0.0
    i, k, j = np.meshgrid(np.arange(2 * nx), np.arange(ny + 1), np.arange(2 * nz), indexing="ij")
    m = ((i + j + k) % 2) == 0
    pos = np.column_stack([(i[m] + 0.25) * hx, ylo + k[m] * hy, (j[m] + 0.25) * hz])
    steps = [hx, hz] + ([hy] if ny > 0 else [])
    if ny > 0:
        nn = min(math.hypot(hx, hz), math.hypot(hx, hy), math.hypot(hz, hy), 2 * hx, 2 * hz, 2 * hy)
    else:
        nn = min(math.hypot(hx, hz), 2 * hx, 2 * hz)
    return pos, nn


def _ball_jitter(n: int, r: float, rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * (r * rng.random(n) ** (1.0 / 3.0))[:, None]


def _mc_sweeps(pos: np.ndarray, Lx: float, Lz: float, ylo: float, yhi: float, sweeps: int, step: float,
               rng: np.random.Generator, obstacles: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Hard-sphere Monte Carlo (diameter 1) without overlaps on a :class:`_Checkerboard` (8 passes a sweep): a
    move is accepted if the new centre clears all other particles' current centres, stays in
    ``ylo <= y <= yhi`` and clears the fixed ``obstacles`` (glued spheres). The step adapts towards 30-50 %
    acceptance. Returns (positions, last acceptance)."""
    if sweeps <= 0 or len(pos) < 2:
        return pos, math.nan
    pos = pos.copy()
    step_max = 0.45
    cell = 1.0 + 2.0 * step_max
    ncx, ncz = int(Lx // cell), int(Lz // cell)
    ncy = max(1, int((yhi - ylo + 1.0) // cell))
    if ncx < 2 or ncz < 2:
        return pos, math.nan
    board = _Checkerboard((ncx, ncy, ncz), (True, False, True))
    box = np.array([Lx, yhi - ylo + 10.0, Lz])
    shift = np.array([0.0, 5.0 - ylo, 0.0])
    acc_rate = math.nan
    for _ in range(sweeps):
        n_try = n_acc = 0
        for par in range(board.passes):
            ix = np.minimum((pos[:, 0] / (Lx / ncx)).astype(int), ncx - 1)
            iz = np.minimum((pos[:, 2] / (Lz / ncz)).astype(int), ncz - 1)
            iy = np.clip(((pos[:, 1] - ylo + 0.5) / cell).astype(int), 0, ncy - 1)
            mv = board.movers((ix, iy, iz), par, rng)
            if len(mv) == 0:
                continue
            new = pos[mv] + _ball_jitter(len(mv), step, rng)
            new[:, 0] %= Lx
            new[:, 2] %= Lz
            ok = (new[:, 1] >= ylo) & (new[:, 1] <= yhi)
            allp = pos if obstacles is None else np.concatenate([pos, obstacles])
            ok &= board.clear(allp + shift, new + shift, mv, box)
            pos[mv[ok]] = new[ok]
            n_try += len(mv)
            n_acc += int(ok.sum())
        acc_rate = n_acc / max(n_try, 1)
        if acc_rate > 0.5:
            step = min(step_max, step * 1.3)
        elif acc_rate < 0.3:
            step = max(0.005, step * 0.7)
    return pos, acc_rate


# ----------------------------------------------------------------------------------------------
# the scene
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Geometry:
    """Realized Couette scene geometry (see module docstring for all definitions)."""

    psi_requested: float
    psi: float                     # realized bumpiness (hex: exact; = requested)
    s: float                       # glued centre spacing 2 sin(psi)
    wall: str
    n_x: int                       # glued spheres per row (hex) / 0 (disordered)
    n_z: int                       # rows (even) / 0
    H: float
    Lx_requested: float
    Lz_requested: float
    Lx: float
    Lz: float
    xlo: float
    xhi: float
    ylo: float
    yhi: float
    zlo: float
    zhi: float
    N: int
    n_glued: int                   # per wall
    pocket_depth: float            # delta used in nu_bar (per wall; see nu_definition)
    pocket_depth_centre: float     # admissible-centre volume per unit area below y = 1/2
    pocket_depth_material: float   # flowing-material volume per unit area below y = 0 (nan if not computed)
    nu_definition: str
    accessible_volume: float       # Lx Lz (H + 2 delta)
    nu_bar: float                  # N (pi/6) / accessible_volume
    nu_slab: float                 # N (pi/6) / (Lx Lz H)  (without the pockets)
    init: str
    seed: int
    pos_flow: np.ndarray = field(repr=False)
    vel_flow: np.ndarray = field(repr=False)
    pos_bottom: np.ndarray = field(repr=False)
    pos_top: np.ndarray = field(repr=False)
    notes: tuple = ()

    @property
    def box(self) -> tuple[float, float, float, float, float, float]:
        return (self.xlo, self.xhi, self.ylo, self.yhi, self.zlo, self.zhi)

    @property
    def n_glued_total(self) -> int:
        return 2 * self.n_glued

    def as_dict(self) -> dict:
        """Scalars for scene.json (arrays left out)."""
        keys = ["psi_requested", "psi", "s", "wall", "n_x", "n_z", "H", "Lx_requested", "Lz_requested", "Lx", "Lz",
                "xlo", "xhi", "ylo", "yhi", "zlo", "zhi", "N", "n_glued", "pocket_depth", "pocket_depth_centre",
                "pocket_depth_material", "nu_definition", "accessible_volume",
                "nu_bar", "nu_slab", "init", "seed"]
        d = {k: getattr(self, k) for k in keys}
        d["n_glued_total"] = self.n_glued_total
        d["nu_bar_definition"] = ("N (pi/6) / (Lx Lz (H + 2 delta)); delta = " + (
            "volume per unit wall area of admissible flowing-sphere centres below y = 1/2 (above y = H - 1/2)"
            if self.nu_definition == "centre" else
            "volume per unit wall area below y = 0 (above y = H) reachable by flowing-sphere material")
            + " (lammps_inputs.geometry)")
        for k in ("pocket_depth_material",):
            if isinstance(d[k], float) and math.isnan(d[k]):
                d[k] = None
        d["notes"] = list(self.notes)
        return d


def _num(name, v, lo=None, hi=None, lo_open=True, hi_open=True):
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number (got {v!r})") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite (got {v!r})")
    bad = (lo is not None and (x <= lo if lo_open else x < lo)) or (hi is not None and (x >= hi if hi_open else x > hi))
    if bad:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must be in {lb}{lo if lo is not None else '-inf'}, "
                         f"{hi if hi is not None else 'inf'}{rb} (got {v!r})")
    return x


def nu_bar_of(N: int, psi: float, H: float, area: float, definition: str = "centre") -> float:
    """``nu_bar`` of N flowing spheres between hexagonal walls of bumpiness psi, wall area ``area``."""
    delta = hex_centre_pocket_depth(psi) if definition == "centre" else hex_pocket_depth(psi)
    return N * SPHERE_VOLUME / (area * (H + 2.0 * delta))


def build_geometry(psi, H=18.0, Lx=20.0, Lz=10.0, nu_bar=None, N=None, wall="hex", init="rest", seed=0,
                   profile=None, mc_sweeps=20, pocket_grid=0.01, nu_definition="centre") -> Geometry:
    """Build the scene. Give exactly one of ``nu_bar`` (then ``N = round(nu_bar V_acc/(pi/6))``) or ``N``.

    Raises ValueError naming the parameter and its allowed range for: psi outside [pi/6, pi/3], H, Lx, Lz not
    positive (or too small for the scene), nu_bar outside (0, 0.636), N < 1 or more spheres than fit, wall or
    init unknown, init="theory" without a valid profile.
    """
    psi, H, Lx_req, Lz_req, nu_bar, N = _checked_inputs(psi, H, Lx, Lz, nu_bar, N, wall, init, nu_definition)
    seed = int(seed)
    rng = np.random.default_rng(seed)
    notes: list[str] = []
    w = _walls(psi, Lx_req, Lz_req, wall, nu_definition, pocket_grid, rng, notes)
    delta = w.delta_c if nu_definition == "centre" else w.delta_m
    A = w.Lx * w.Lz
    V_acc = A * (H + 2.0 * delta)
    N, nu_real = _sphere_count(N, nu_bar, V_acc)
    pos = _initial_positions(N, w, H, init, profile, mc_sweeps, rng, notes)
    vel = _initial_velocities(pos, init, H, profile, rng)
    pos_b = np.column_stack([w.xz_b[:, 0], np.full(len(w.xz_b), -0.5), w.xz_b[:, 1]])
    pos_t = np.column_stack([w.xz_t[:, 0], np.full(len(w.xz_t), H + 0.5), w.xz_t[:, 1]])
    notes.append(f"nu_bar = {nu_real:.4f} with pocket depth delta = {delta:.4f} per wall "
                 f"(slab-only concentration {N * SPHERE_VOLUME / (A * H):.4f})")
    return Geometry(psi_requested=psi, psi=psi, s=w.s, wall=wall, n_x=w.n_x if wall == "hex" else 0,
                    n_z=w.n_z if wall == "hex" else 0, H=H, Lx_requested=Lx_req, Lz_requested=Lz_req, Lx=w.Lx,
                    Lz=w.Lz, xlo=0.0, xhi=w.Lx, ylo=-1.0, yhi=H + 1.0, zlo=0.0, zhi=w.Lz, N=N, n_glued=len(w.xz_b),
                    pocket_depth=delta, pocket_depth_centre=w.delta_c, pocket_depth_material=w.delta_m,
                    nu_definition=nu_definition, accessible_volume=V_acc, nu_bar=nu_real,
                    nu_slab=N * SPHERE_VOLUME / (A * H), init=init, seed=seed, pos_flow=pos, vel_flow=vel,
                    pos_bottom=pos_b, pos_top=pos_t, notes=tuple(notes))


def _checked_inputs(psi, H, Lx, Lz, nu_bar, N, wall, init, nu_definition):
    """The scene's inputs as numbers, or ValueError naming the parameter and its allowed range."""
    psi = _num("psi", psi)
    if not (PSI_MIN - _TOL <= psi <= PSI_MAX + _TOL):
        raise ValueError(f"psi must be in [pi/6, pi/3] = [{PSI_MIN:.6f}, {PSI_MAX:.6f}] (got {psi!r}): below pi/6 "
                         f"glued spheres overlap, above pi/3 flowing spheres fall through the holes to the flat wall")
    H = _num("H", H, 0.0)
    if H < 2.0:
        raise ValueError(f"H must be >= 2 (got {H!r}): the gap must hold flowing spheres")
    Lx_req = _num("Lx", Lx, 0.0)
    Lz_req = _num("Lz", Lz, 0.0)
    if wall not in ("hex", "disordered"):
        raise ValueError(f"wall must be 'hex' or 'disordered' (got {wall!r})")
    if nu_definition not in ("centre", "material"):
        raise ValueError(f"nu_definition must be 'centre' or 'material' (got {nu_definition!r})")
    if init not in ("rest", "linear", "theory"):
        raise ValueError(f"init must be 'rest', 'linear' or 'theory' (got {init!r})")
    if (nu_bar is None) == (N is None):
        raise ValueError("give exactly one of nu_bar or N")
    if nu_bar is not None:
        nu_bar = _num("nu_bar", nu_bar, 0.0, NU_MAX)
    if N is not None:
        if isinstance(N, bool) or int(N) != N or N < 1:
            raise ValueError(f"N must be an integer >= 1 (got {N!r})")
        N = int(N)
    return psi, H, Lx_req, Lz_req, nu_bar, N


def _sphere_count(N, nu_bar, V_acc) -> tuple[int, float]:
    """N (from nu_bar if not given) and the realized nu_bar = N (pi/6) / V_acc, which must be below NU_MAX."""
    if N is None:
        N = int(round(nu_bar * V_acc / SPHERE_VOLUME))
        if N < 1:
            raise ValueError(f"nu_bar = {nu_bar} gives N = 0 in this box")
    nu_real = N * SPHERE_VOLUME / V_acc
    if not nu_real < NU_MAX:
        raise ValueError(f"N = {N} gives nu_bar = {nu_real:.4f}; N must give nu_bar in (0, {NU_MAX}) "
                         f"(N < {int(NU_MAX * V_acc / SPHERE_VOLUME)})")
    return N, nu_real


# ----------------------------------------------------------------------------------------------
# walls
# ----------------------------------------------------------------------------------------------
@dataclass
class _Walls:
    """The realized box and the glued layers (horizontal centres), with their centre / material pocket depths."""

    s: float
    n_x: int
    n_z: int
    Lx: float
    Lz: float
    xz_b: np.ndarray
    xz_t: np.ndarray
    delta_c: float
    delta_m: float


def _walls(psi, Lx_req, Lz_req, wall, nu_definition, pocket_grid, rng, notes) -> _Walls:
    """Box fitted to the hexagonal lattice of spacing ``2 sin(psi)``, then the two glued layers."""
    s = 2.0 * math.sin(psi)
    n_x, n_z = fit_box(s, Lx_req, Lz_req)
    Lx_r = n_x * s
    Lz_r = n_z * s * math.sqrt(3.0) / 2.0
    if Lx_r < 2.0 or Lz_r < 2.0:
        raise ValueError(f"Lx and Lz must give a box of at least 2 x 2 (got Lx={Lx_req!r}, Lz={Lz_req!r})")
    for name, a, b in (("Lx", Lx_req, Lx_r), ("Lz", Lz_req, Lz_r)):
        if abs(b / a - 1.0) > 1e-12:
            notes.append(f"{name} realized {b:.6f} instead of {a:g} ({100 * (b / a - 1):+.2f} %): box fitted to the "
                         f"hexagonal lattice (n_x = {n_x}, n_z = {n_z} rows, even), psi kept exact")
    xz = hex_lattice(s, n_x, n_z)
    if wall == "hex":
        delta_c = hex_centre_pocket_depth(round(psi, 15))
        delta_m = hex_pocket_depth(round(psi, 15), pocket_grid) if nu_definition == "material" else math.nan
        notes.append(f"hex walls: {n_x} x {n_z} = {n_x * n_z} glued spheres per wall, s = {s:.6f}, "
                     f"psi = {psi:.6f} realized exactly")
        thesis = {round(math.pi / 5, 6): 170, round(math.pi / 3, 6): 77}.get(round(psi, 6))
        if thesis is not None and n_x * n_z != thesis and abs(Lx_req - 20) < 1e-9 and abs(Lz_req - 10) < 1e-9:
            notes.append(f"the thesis used {thesis} per wall in 20 x 10 at this psi; {thesis} = 7 x 11 needs an odd "
                         f"number of rows, which is not periodic; same count density here "
                         f"({n_x * n_z / (Lx_r * Lz_r):.4f} vs {thesis / 200:.4f} per unit area)")
        return _Walls(s, n_x, n_z, Lx_r, Lz_r, xz, xz, delta_c, delta_m)
    xz_b = _disordered_layer(xz, Lx_r, Lz_r, rng)
    xz_t = _disordered_layer(xz, Lx_r, Lz_r, rng)
    cb = centre_pocket_depth(xz_b, Lx_r, Lz_r, n_grid=0.02)
    ct = centre_pocket_depth(xz_t, Lx_r, Lz_r, n_grid=0.02)
    delta_m = math.nan
    if nu_definition == "material":
        db = pocket_depth(xz_b, Lx_r, Lz_r, n_grid=max(pocket_grid, 0.04))
        dtp = pocket_depth(xz_t, Lx_r, Lz_r, n_grid=max(pocket_grid, 0.04))
        delta_m = 0.5 * (db + dtp)
    deep = [_deepest_hole_centre(q, Lx_r, Lz_r) for q in (xz_b, xz_t)]
    notes.append(f"disordered walls: {n_x * n_z} glued spheres per wall (random sequential addition, or a "
                 f"compressed hard-disk liquid; hex count density of psi); centre pocket depths bottom {cb:.4f}, top "
                 f"{ct:.4f} (mean used); lowest flowing centre over the largest hole y = {deep[0]:.3f} (bottom; top "
                 f"mirrored {deep[1]:.3f}); bond order global / local |psi_6| bottom "
                 + " / ".join(f"{v:.3f}" for v in layer_psi6(xz_b, Lx_r, Lz_r)) + ", top "
                 + " / ".join(f"{v:.3f}" for v in layer_psi6(xz_t, Lx_r, Lz_r)) + " (hex lattice 1 / 1)")
    if min(deep) <= -0.5 + 1e-9:
        notes.append("some holes of the disordered walls are large enough for flowing spheres to reach the flat "
                     "walls (centre at y = -0.5); they may be trapped there")
    return _Walls(s, n_x, n_z, Lx_r, Lz_r, xz_b, xz_t, 0.5 * (cb + ct), delta_m)


def layer_psi6(q: np.ndarray, Lx: float, Lz: float) -> tuple[float, float]:
    """Bond-orientational order of a glued layer (horizontal centres ``q``, periodic): global |<psi_6>| and the mean
    local |psi_6| over each centre's 6 nearest neighbours (both 1 on the hexagonal lattice; the global value of an
    uncorrelated layer of n disks ~ 1/sqrt(n))."""
    box = np.array([Lx, Lz])
    _, k = cKDTree(q, boxsize=box).query(q, k=7)
    v = q[k[:, 1:]] - q[:, None, :]
    v -= box * np.round(v / box)
    loc = np.exp(6j * np.arctan2(v[..., 1], v[..., 0])).mean(axis=1)
    return float(abs(loc.mean())), float(np.abs(loc).mean())


def _deepest_hole_centre(q: np.ndarray, Lx: float, Lz: float) -> float:
    """Lowest admissible flowing centre of a layer: over the hole with the largest empty circle (Delaunay
    circumradius R), at ``y = -1/2 + sqrt(1 - R^2)``."""
    im = _images(q, Lx, Lz, 3.0)
    P = im[Delaunay(im).simplices]
    a_ = np.linalg.norm(P[:, 1] - P[:, 2], axis=1)
    b_ = np.linalg.norm(P[:, 0] - P[:, 2], axis=1)
    c_ = np.linalg.norm(P[:, 0] - P[:, 1], axis=1)
    area2 = np.abs((P[:, 1, 0] - P[:, 0, 0]) * (P[:, 2, 1] - P[:, 0, 1])
                   - (P[:, 1, 1] - P[:, 0, 1]) * (P[:, 2, 0] - P[:, 0, 0]))
    centre = P.mean(axis=1)
    inside = (centre[:, 0] > 0) & (centre[:, 0] < Lx) & (centre[:, 1] > 0) & (centre[:, 1] < Lz)
    R = (a_ * b_ * c_ / np.maximum(2 * area2, 1e-300))[inside]
    return float(-0.5 + math.sqrt(max(0.0, 1.0 - min(1.0, R.max() ** 2))))


# ----------------------------------------------------------------------------------------------
# initial positions and velocities of the flowing spheres
# ----------------------------------------------------------------------------------------------
def _initial_positions(N, w: _Walls, H, init, profile, mc_sweeps, rng, notes) -> np.ndarray:
    """Jittered FCC sites in ``0.5 <= y <= H - 0.5`` (following ``profile`` nu for init='theory'), then hard-sphere
    Monte Carlo in the whole accessible space (not for init='theory': it would flatten nu(y))."""
    ylo_c, yhi_c = 0.5, H - 0.5
    a_min = math.sqrt(2.0) * (1.0 + 1e-6)
    sites, nn = _fcc_sites(w.Lx, w.Lz, ylo_c, yhi_c, a_min)
    if len(sites) < N or nn < 1.0:
        raise ValueError(f"N = {N} spheres do not fit in the gap 0.5 <= y <= H - 0.5 of this box "
                         f"(at most {len(sites)} on the densest lattice used; lower N or nu_bar)")
    if init == "theory":
        pos = sites[_sites_following_profile(sites, profile, N, rng)]
    else:
        sites, nn = _spaced_sites(N, w.Lx, w.Lz, ylo_c, yhi_c, a_min, len(sites))
        pos = sites[rng.choice(len(sites), size=N, replace=False)]
    jit = 0.5 * (nn - 1.0) * (1.0 - 1e-9)
    if jit > 0:
        pos = pos + _ball_jitter(N, jit, rng)
        pos[:, 1] = np.clip(pos[:, 1], ylo_c, yhi_c)
        pos[:, 0] %= w.Lx
        pos[:, 2] %= w.Lz
    if mc_sweeps and init != "theory":
        # Monte Carlo in the whole accessible space: centres may enter the wall pockets (counted in nu_bar)
        obst = np.concatenate([np.column_stack([w.xz_b[:, 0], np.full(len(w.xz_b), -0.5), w.xz_b[:, 1]]),
                               np.column_stack([w.xz_t[:, 0], np.full(len(w.xz_t), H + 0.5), w.xz_t[:, 1]])])
        pos, acc = _mc_sweeps(pos, w.Lx, w.Lz, -0.5, H + 0.5, int(mc_sweeps), 0.25, rng, obstacles=obst)
        n_pock = int(np.sum((pos[:, 1] < 0.5) | (pos[:, 1] > H - 0.5)))
        notes.append(f"initial state: jittered FCC sites in 0.5 <= y <= H - 0.5, then {int(mc_sweeps)} hard-sphere "
                     f"MC sweeps in the whole accessible space, glued spheres as obstacles (last acceptance "
                     f"{acc:.2f}; {n_pock} centres in the wall pockets)")
    elif mc_sweeps and init == "theory":
        notes.append("init='theory': no Monte Carlo relaxation (it would flatten the nu(y) profile)")
    return pos


def _spaced_sites(N, Lx, Lz, ylo, yhi, a_min, n_densest) -> tuple[np.ndarray, float]:
    """The largest FCC spacing with N / occupancy sites (occupancy 0.8 if the densest lattice allows: random
    vacancies; else as many as needed): more room for jitter and Monte Carlo moves."""
    need = N / 0.8 if n_densest >= N / 0.8 else N
    lo_a, hi_a = a_min, a_min * 3.0
    for _ in range(50):
        mid = 0.5 * (lo_a + hi_a)
        if len(_fcc_sites(Lx, Lz, ylo, yhi, mid)[0]) >= need:
            lo_a = mid
        else:
            hi_a = mid
    return _fcc_sites(Lx, Lz, ylo, yhi, lo_a)


def _sites_following_profile(sites, profile, N, rng) -> np.ndarray:
    """Indices of N sites drawn with probability proportional to the profile's nu(y): N is allocated over the
    lattice layers in proportion to nu(y_layer) x (sites in layer), capped by the layer's capacity (largest
    remainder, overflow redistributed), then sites are picked at random per layer."""
    if profile is None or not all(k in profile for k in ("y", "nu", "u", "T")):
        raise ValueError("profile must be a dict with keys y, nu, u, T for init='theory'")
    py = np.asarray(profile["y"], float)
    pn = np.asarray(profile["nu"], float)
    if np.any(pn < 0) or not np.any(pn > 0) or np.any(np.asarray(profile["T"], float) < 0):
        raise ValueError("profile nu must be >= 0 (not all zero) and profile T >= 0")
    order = np.argsort(py)
    w = np.interp(sites[:, 1], py[order], pn[order])
    layers, inv = np.unique(np.round(sites[:, 1], 9), return_inverse=True)
    cap = np.bincount(inv, minlength=len(layers))
    wl = np.bincount(inv, weights=w, minlength=len(layers))          # = nu(y_l) * cap_l
    if np.count_nonzero(w > 0) < N:
        raise ValueError(f"profile nu is positive at fewer lattice sites than N = {N}")
    alloc = _largest_remainder(N, wl, cap)
    return np.concatenate([rng.choice(np.flatnonzero(inv == l), size=alloc[l], replace=False)
                           for l in np.flatnonzero(alloc)])


def _largest_remainder(N: int, weight: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """N items over bins in proportion to ``weight``, at most ``cap`` per bin (overflow redistributed)."""
    alloc = np.zeros(len(weight), int)
    free = weight > 0
    for _ in range(len(weight) + 1):
        left = N - alloc.sum()
        if left <= 0:
            break
        share = np.where(free, weight, 0.0)
        exact = left * share / share.sum()
        add = np.minimum(np.floor(exact).astype(int), cap - alloc)
        rem = left - add.sum()
        if rem > 0:
            frac = np.where(free & (alloc + add < cap), exact - np.floor(exact), -1.0)
            top = np.argsort(-frac)[:rem]
            add[top[frac[top] >= 0]] += 1
        alloc += add
        free &= alloc < cap
    if alloc.sum() != N:
        raise ValueError(f"could not distribute N = {N} over the lattice following profile nu")
    return alloc


def _initial_velocities(pos, init, H, profile, rng) -> np.ndarray:
    """rest: zero; linear: ``u_x = y/H`` (0 at the bottom wall, V = 1 at the top); theory: ``u(y) e_x`` plus a
    Maxwellian of temperature ``T(y)``."""
    if init == "rest":
        return np.zeros_like(pos)
    if init == "linear":
        vel = np.zeros_like(pos)
        vel[:, 0] = np.clip(pos[:, 1] / H, 0.0, 1.0)
        return vel
    order = np.argsort(profile["y"])
    pyy = np.asarray(profile["y"], float)[order]
    u = np.interp(pos[:, 1], pyy, np.asarray(profile["u"], float)[order])
    T = np.interp(pos[:, 1], pyy, np.asarray(profile["T"], float)[order])
    vel = rng.normal(size=pos.shape) * np.sqrt(T)[:, None]
    vel[:, 0] += u
    return vel
