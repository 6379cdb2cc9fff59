#!/usr/bin/env python3
"""Writes random QPs of the CLF-CBF controller's shape and python3-cvxopt's solutions.

    u = [v, omega, lambda1, lambda2, alpha1, alpha2],  min 1/2 u'Hu + F'u,  lbx <= u <= ubx,
    A u <= b  with two soft CLF rows (through the slacks lambda) and, per obstacle, a
    centre-distance row (v, alpha1) and a look-ahead row (v, omega, alpha2), the shape of an
    earlier external benchmark set. About a tenth get an extra row contradicting one of the others
    (a'u >= b + delta), which makes them infeasible.

Output: one file per cost variant (H, F are per file in the format), in the qp-bench ".qpb"
format (described in tests/controller/qpb_reader.hpp) read by tests/controller/qpb_reader.hpp, with cvxopt's
optimum as u_ref and its objective as f_ref; f_ref = NaN marks an instance cvxopt certified
primal infeasible. Instances cvxopt could not solve to tolerance are left out (counted on
stdout), so the C++ side compares only against certified answers.
"""
import argparse
import math
import os
import struct
import sys

import numpy as np
from cvxopt import matrix, solvers

NV = 6
BIG = 1e20
# (H diagonal, F): the controller's own, then variants with other weights and alpha curvature.
VARIANTS = [
    ([1, 1, 1, 1, 1e-6, 1e-6], [0, 0, 0, 0, 10, 1]),
    ([2, 0.5, 10, 10, 1e-4, 1e-4], [-1, 0.5, 0, 0, 1, 1]),
    ([1, 1, 100, 100, 1e-5, 1e-5], [-2, 0, 0, 0, 5, 5]),
    ([0.1, 5, 1, 1, 1e-6, 1e-6], [0, -3, 0, 0, 10, 1]),
]


def random_instance(rng, infeasible):
    n_obs = int(rng.integers(0, 33))
    rows, rhs = [], []
    rows.append([rng.uniform(-1, 1), 0, -1, 0, 0, 0])
    rhs.append(rng.uniform(-10, 0))
    rows.append([rng.uniform(-1, 1), rng.uniform(-3, 3), 0, -1, 0, 0])
    rhs.append(rng.uniform(-10, 0))
    for _ in range(n_obs):
        rows.append([rng.uniform(-1, 1), 0, 0, 0, -rng.uniform(0.05, 5), 0])
        rhs.append(0.0)
        rows.append([rng.uniform(-1, 1), rng.uniform(-0.4, 0.4), 0, 0, 0, -rng.uniform(0.05, 5)])
        rhs.append(0.0)
    if infeasible:
        # A row with a = 0 in v cannot conflict with the box; pick one that involves v.
        j = int(rng.integers(0, len(rows)))
        rows.append([-a for a in rows[j]])
        rhs.append(-rhs[j] - rng.uniform(1e-3, 1.0))
    lbx = [-0.5, -1.5, -BIG, -BIG, 0.1, 0.1]
    ubx = [1.0, 1.5, BIG, BIG, 10.0, 10.0]
    return np.array(rows, dtype=float), np.array(rhs, dtype=float), lbx, ubx


def solve(H, F, A, b, lbx, ubx):
    """cvxopt's QP solver at tight tolerances. It has no infeasibility detection, so when it
    does not converge, cvxopt's LP solver decides feasibility of {G u <= h} (min 0) and its
    primal infeasibility certificate is kept."""
    G = [A]
    h = [b]
    for i in range(NV):
        e = np.zeros(NV)
        e[i] = 1.0
        if ubx[i] < BIG:
            G.append(e[None, :])
            h.append(np.array([ubx[i]]))
        if lbx[i] > -BIG:
            G.append(-e[None, :])
            h.append(np.array([-lbx[i]]))
    G = np.vstack(G)
    h = np.concatenate(h)
    args = (matrix(np.diag(np.array(H, dtype=float))), matrix(np.array(F, dtype=float)),
            matrix(G), matrix(h))
    solvers.options.update({"show_progress": False, "abstol": 1e-12, "reltol": 1e-12,
                            "feastol": 1e-12, "maxiters": 200})
    res = solvers.qp(*args)
    if res["status"] == "optimal":
        return res
    solvers.options.update({"abstol": 1e-7, "reltol": 1e-6, "feastol": 1e-7, "maxiters": 100})
    res = solvers.lp(matrix(np.zeros(NV)), matrix(G), matrix(h))
    if res["status"] != "primal infeasible":
        res["status"] = "unknown"  # only a tight optimum or a certificate is kept
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--count", type=int, default=10000, help="instances over all variants")
    ap.add_argument("--seed", type=int, default=20261214)
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    per_variant = (args.count + len(VARIANTS) - 1) // len(VARIANTS)
    kept = {"optimal": 0, "infeasible": 0, "dropped": 0}
    for vi, (H, F) in enumerate(VARIANTS):
        records = []
        for _ in range(per_variant):
            infeasible = rng.random() < 0.1
            A, b, lbx, ubx = random_instance(rng, infeasible)
            res = solve(H, F, A, b, lbx, ubx)
            if res["status"] == "optimal":
                x = np.array(res["x"]).ravel()
                f = 0.5 * float(np.dot(np.array(H) * x, x)) + float(np.dot(F, x))
                kept["optimal"] += 1
            elif res["status"] == "primal infeasible":
                x = np.zeros(NV)
                f = math.nan
                kept["infeasible"] += 1
            else:
                kept["dropped"] += 1
                continue
            records.append((A, b, lbx, ubx, x, f))
        path = os.path.join(args.out_dir, "cvxopt_variant%d.qpb" % vi)
        with open(path, "wb") as out:
            out.write(b"QPB1")
            out.write(struct.pack("<iii", -1, len(records), NV))
            out.write(struct.pack("<%dd" % NV, *H))
            out.write(struct.pack("<%dd" % NV, *F))
            for A, b, lbx, ubx, x, f in records:
                out.write(struct.pack("<ii", A.shape[0], 0))
                out.write(struct.pack("<%dd" % NV, *lbx))
                out.write(struct.pack("<%dd" % NV, *ubx))
                out.write(A.astype("<f8").tobytes())
                out.write(b.astype("<f8").tobytes())
                out.write(struct.pack("<%dd" % NV, *x))
                out.write(struct.pack("<d", f))
    print("seed %d: %d optimal, %d infeasible, %d dropped (cvxopt not converged)"
          % (args.seed, kept["optimal"], kept["infeasible"], kept["dropped"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
