#!/usr/bin/env python3
"""Reference optima for the generated qp-bench problems, by python3-cvxopt (not our solver).

    qpb_reference.py DIR

For every DIR/<name>.problems.qpb (written by qpb_generate), writes DIR/<name>.qpb: the same
bytes with u_ref and f_ref filled in. Run with Debian's /usr/bin/python3 (python3-cvxopt,
python3-numpy). Per instance:

1. cvxopt's interior-point QP solver (tolerances 1e-10); fixed variables (lower = upper, the
   avoid mode's alpha1) are equality constraints, bounds of magnitude >= 1e20 are none.
2. Polish: an interior point is only accurate to ~1e-9, the tests compare at 1e-8, so the
   constraints cvxopt finds active (multiplier or slack) are solved as equalities with the
   KKT system, and the active set corrected (drop a negative multiplier, add a violated row)
   until the point is primal feasible with non-negative multipliers. Of parallel rows (the
   barrier rows and v's bounds all involve v alone) only the tightest is kept: the others are
   redundant, and solved as equalities together they would contradict each other.
3. Check it here (stationarity, feasibility, signs); qpb_generate --certify then checks every
   reference again with the C++ KKT checker (tests/controller/qp_kkt.hpp).

Exits 1, writing nothing for that file, if any instance fails.
"""
import glob
import multiprocessing
import os
import struct
import sys

import numpy as np
from cvxopt import matrix, solvers

BIG = 1e20
TOL = 1e-11


def read_problems(path):
    data = open(path, "rb").read()
    assert data[:4] == b"QPB1", path
    n, count, nv = struct.unpack_from("<iii", data, 4)
    off = 16
    H = np.array(struct.unpack_from("<%dd" % nv, data, off)); off += 8 * nv
    F = np.array(struct.unpack_from("<%dd" % nv, data, off)); off += 8 * nv
    header = data[:off]
    items = []
    for _ in range(count):
        start = off
        m, _traj = struct.unpack_from("<ii", data, off); off += 8
        lbx = np.array(struct.unpack_from("<%dd" % nv, data, off)); off += 8 * nv
        ubx = np.array(struct.unpack_from("<%dd" % nv, data, off)); off += 8 * nv
        A = np.array(struct.unpack_from("<%dd" % (m * nv), data, off)).reshape(m, nv)
        off += 8 * m * nv
        b = np.array(struct.unpack_from("<%dd" % m, data, off)); off += 8 * m
        problem_bytes = data[start:off]
        off += 8 * nv + 8  # u_ref, f_ref placeholders
        items.append((problem_bytes, A, b, lbx, ubx))
    assert off == len(data), path
    return header, H, F, items


def inequalities(A, b, lbx, ubx):
    """G u <= h: the rows, then the finite non-fixed bounds; and the fixed variables."""
    nv = A.shape[1]
    G, h, fixed = [A], [b], []
    for i in range(nv):
        if lbx[i] == ubx[i]:
            fixed.append(i)
            continue
        e = np.zeros((1, nv))
        e[0, i] = 1.0
        if ubx[i] < BIG:
            G.append(e)
            h.append([ubx[i]])
        if lbx[i] > -BIG:
            G.append(-e)
            h.append([-lbx[i]])
    return np.vstack(G), np.concatenate([np.ravel(x) for x in h]), fixed


def kkt_point(H, F, G, h, E, e, active):
    """Minimiser of 1/2 u'Hu + F'u with G[active] u = h[active] and E u = e. Variables held by
    an active bound or a fixed value are set to it exactly (a bound row is a unit vector), the
    others come from the KKT system of the remaining rows (least squares for the multipliers,
    so dependent rows are fine: u is unique as H > 0), with one step of iterative refinement:
    the rows reach 1e2 and the alpha curvature is 1e-6, and residuals of 1e-12 would show as
    KKT complementarity of 1e-10 in the certification."""
    nv = len(F)
    C = np.vstack([G[active], E])
    d = np.concatenate([h[active], e])
    unit = (np.count_nonzero(C, axis=1) == 1)
    u = np.zeros(nv)
    held = np.zeros(nv, dtype=bool)
    for row, rhs in zip(C[unit], d[unit]):
        i = int(np.flatnonzero(row)[0])
        u[i] = rhs / row[i]
        held[i] = True
    free = ~held
    Cr, dr = C[~unit][:, free], d[~unit] - C[~unit][:, held] @ u[held]
    nf, k = int(free.sum()), Cr.shape[0]
    K = np.zeros((nf + k, nf + k))
    K[:nf, :nf] = np.diag(H[free])
    K[:nf, nf:] = Cr.T
    K[nf:, :nf] = Cr
    rhs = np.concatenate([-F[free], dr])
    sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
    sol += np.linalg.lstsq(K, rhs - K @ sol, rcond=None)[0]
    u[free] = sol[:nf]
    # Multipliers of every active row of G (bound rows included) from stationarity.
    Ga = G[active]
    grad = H * u + F
    lam = np.linalg.lstsq(np.vstack([Ga, E]).T, -grad, rcond=None)[0][:Ga.shape[0]]
    return u, lam


def tightest_of_parallel(G, h):
    """Drops every row that a parallel row with the same direction makes redundant. The
    barrier rows involve v alone, so they are parallel to each other and to v's bounds; active
    together as equalities they would be inconsistent (the active-set step below would cycle)."""
    norms = np.linalg.norm(G, axis=1)
    rows = np.flatnonzero(norms > 0.0)  # a zero row is 0 <= h: the problems are feasible
    directions = np.round(G[rows] / norms[rows, None], 14)
    offsets = h[rows] / norms[rows]
    _, group = np.unique(directions, axis=0, return_inverse=True)
    group = group.ravel()
    order = np.lexsort((offsets, group))  # by group, tightest first
    first = order[np.r_[True, group[order][1:] != group[order][:-1]]]
    keep = np.sort(rows[first])
    return G[keep], h[keep]


def reference(H, F, A, b, lbx, ubx):
    G, h, fixed = inequalities(A, b, lbx, ubx)
    G, h = tightest_of_parallel(G, h)
    nv = len(F)
    E = np.zeros((len(fixed), nv))
    for r, i in enumerate(fixed):
        E[r, i] = 1.0
    e = np.array([lbx[i] for i in fixed])
    # cvxopt only has to find the active set (the polish below makes the point exact), which
    # 1e-10 tolerances do reliably; tighter ones cost iterations for digits the polish replaces.
    solvers.options.update({"show_progress": False, "abstol": 1e-10, "reltol": 1e-10,
                            "feastol": 1e-10, "maxiters": 200})
    args = [matrix(np.diag(H)), matrix(F), matrix(G), matrix(h)]
    if fixed:
        args += [matrix(E), matrix(e)]
    res = solvers.qp(*args)
    if res["status"] != "optimal" and res["x"] is None:
        raise RuntimeError("cvxopt: %s" % res["status"])
    x = np.array(res["x"]).ravel()
    z = np.array(res["z"]).ravel()
    norms = np.maximum(np.linalg.norm(G, axis=1), 1e-300)
    slack = (h - G @ x) / norms
    active = (z > 1e-9 * max(1.0, z.max(initial=0.0))) | (slack < 1e-9)
    for _ in range(50):
        u, lam = kkt_point(H, F, G, h, E, e, active)
        violation = (G @ u - h) / norms
        idx = np.flatnonzero(active)
        if lam.size and lam.min() < -TOL:
            active[idx[np.argmin(lam)]] = False
            continue
        if violation.max(initial=-1.0) > TOL * (1.0 + np.abs(h).max()):
            active[np.argmax(violation)] = True
            continue
        grad = H * u + F + G[active].T @ lam
        if E.size:
            grad -= E.T @ (E @ grad)  # the fixed variables' multipliers take the rest
        if np.abs(grad).max() > 1e-10 * max(1.0, np.abs(F).max()):
            raise RuntimeError("stationarity %.3g" % np.abs(grad).max())
        return u
    raise RuntimeError("active set did not settle")


def main(argv):
    if len(argv) != 2:
        print(__doc__)
        return 2
    paths = sorted(glob.glob(os.path.join(argv[1], "*.problems.qpb")))
    if not paths:
        print("no *.problems.qpb in %s" % argv[1])
        return 1
    status = 0
    # Instances are independent: at most two worker processes (the machine is shared).
    with multiprocessing.Pool(min(2, os.cpu_count() or 1)) as pool:
        for path in paths:
            status |= solve_file(pool, path)
    return status


def solve_one(args):
    H, F, A, b, lbx, ubx = args
    try:
        return reference(H, F, A, b, lbx, ubx), None
    except (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError) as err:
        return None, str(err)


def solve_file(pool, path):
    """Writes <name>.qpb next to <name>.problems.qpb; 1 (and nothing written) on any failure."""
    header, H, F, items = read_problems(path)
    results = pool.map(solve_one, [(H, F, A, b, lbx, ubx) for _, A, b, lbx, ubx in items],
                       chunksize=50)
    out, failures = [header], 0
    for k, ((problem_bytes, *_), (u, err)) in enumerate(zip(items, results)):
        if u is None:
            failures += 1
            print("%s instance %d: %s" % (path, k, err))
            continue
        f = 0.5 * float(np.dot(H * u, u)) + float(np.dot(F, u))
        out += [problem_bytes, struct.pack("<%dd" % len(u), *u), struct.pack("<d", f)]
    target = path[:-len(".problems.qpb")] + ".qpb"
    if failures:
        print("%s: %d of %d instances without a reference; not written" %
              (target, failures, len(items)))
        return 1
    with open(target, "wb") as out_file:
        out_file.write(b"".join(out))
    print("%s: %d references" % (target, len(items)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
