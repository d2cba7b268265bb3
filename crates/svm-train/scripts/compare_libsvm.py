#!/usr/bin/env python3
"""Times svm-train against scikit-learn's SVC (libsvm) on the same CSV.

Usage: python3 crates/svm-train/scripts/compare_libsvm.py FILE.csv C GAMMA [ENCODING] [EPS] [CACHE_MB]

Both sides use the same inputs: scikit-learn the `x_*` columns of the CSV, svm-train
the ENCODING (default axis_vector) computed from the raw columns; ENCODING must be the
one whose columns the CSV holds (`train_csv synthetic` writes sin_cos, `cargo xtask
train-svm` writes axis_vector). Both standardised with the mean and the
population standard deviation, an RBF kernel, the same C, gamma, tolerance, cache
size and shrinking. Prints each side's time, support vectors and dual objective, and
the ratio svm-train / libsvm (< 1: svm-train is faster). Needs `pip install
scikit-learn numpy`; builds the example in release mode first.
"""
import json
import subprocess
import sys
import time

import numpy as np
from sklearn.svm import SVC


def main():
    path, c, gamma = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    encoding = sys.argv[4] if len(sys.argv) > 4 else "axis_vector"
    eps = float(sys.argv[5]) if len(sys.argv) > 5 else 1e-3
    cache = float(sys.argv[6]) if len(sys.argv) > 6 else 200.0
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    cols = [i for i, h in enumerate(header) if h.startswith("x_")]
    if not cols:
        sys.exit("the CSV has no x_* (encoded) columns")
    x = data[:, cols]
    y = np.where(data[:, header.index("label")] > 0.5, 1, -1)
    sd = x.std(axis=0)
    sd[sd < 1e-12] = 1.0
    x = (x - x.mean(axis=0)) / sd
    clf = SVC(C=c, kernel="rbf", gamma=gamma, tol=eps, cache_size=cache, shrinking=True)
    t0 = time.perf_counter()
    clf.fit(x, y)
    sk_s = time.perf_counter() - t0
    sk_acc = float((clf.predict(x) == y).mean())
    # libsvm's objective for the binary problem.
    coef = clf.dual_coef_[0]
    sv = clf.support_vectors_
    d2 = ((sv[:, None, :] - sv[None, :, :]) ** 2).sum(-1) if len(sv) <= 6000 else None
    sk_obj = float(0.5 * coef @ np.exp(-gamma * d2) @ coef - np.abs(coef).sum()) if d2 is not None else float("nan")

    subprocess.run(["cargo", "build", "--release", "-q", "-p", "svm-train", "--example", "train_csv"], check=True)
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "svm-train", "--example", "train_csv", "--",
         path, str(c), str(gamma), encoding, str(eps), str(cache)],
        check=True, capture_output=True, text=True).stdout
    rs = json.loads(out.strip().splitlines()[-1])
    print(json.dumps({
        "n": int(len(y)), "encoding": encoding, "c": c, "gamma": gamma, "eps": eps, "cache_mb": cache,
        "libsvm": {"train_s": sk_s, "n_sv": int(len(sv)), "objective": sk_obj, "train_acc": sk_acc},
        "svm_train": rs,
        "ratio_svm_train_over_libsvm": rs["train_s"] / sk_s,
    }, indent=1))


if __name__ == "__main__":
    main()
