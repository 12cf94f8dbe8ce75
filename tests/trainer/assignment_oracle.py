"""scipy's linear_sum_assignment on the matrices of argv[1], one per line ("ROWS COLS c00 c01 ..."),
written to argv[2] as "TOTAL r0 c0 r1 c1 ..." (the oracle of trainer/src/protoocc/Matching.cpp)."""
import sys

import numpy as np
from scipy.optimize import linear_sum_assignment


def main(src, dst):
    with open(src) as f, open(dst, "w") as out:
        for line in f:
            words = line.split()
            if not words:
                continue
            rows, cols = int(words[0]), int(words[1])
            cost = np.array([float(w) for w in words[2:]], dtype=np.float64).reshape(rows, cols)
            r, c = linear_sum_assignment(cost)
            pairs = " ".join(f"{a} {b}" for a, b in zip(r, c))
            out.write(f"{cost[r, c].sum():.17g} {pairs}\n")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
