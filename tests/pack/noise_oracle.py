"""Independent oracle for the pack's asymmetric noise: the RNG `occnl-asym-splitmix64-v1` as
docs/pack-format.md writes it out, computed with numpy from that text alone, applied to a pack's
refined frame and compared with the pack's noisy frame.

    noise_oracle.py PACK VARIANT SEQUENCE FRAME      exit 0 when every voxel agrees
    noise_oracle.py --draws SEED S F ETA N           print the noisy labels of voxels 0..N-1, label
                                                     v % 21 (20 means 255), one line
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))

M = np.uint64(0xFFFFFFFFFFFFFFFF)


def u64(x):
    return np.uint64(x & 0xFFFFFFFFFFFFFFFF)


def mix64(z):
    z = np.asarray(z, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def counter_hash(seed, a, b, c):
    h = mix64(u64(seed + 0x9E3779B97F4A7C15))
    h = mix64(h ^ u64(a + 0x632BE59BD9B4E019))
    h = mix64(h ^ u64(b + 0x8CB92BA72F3D8DD7))
    return mix64(h ^ u64(c + 0xD6E8FEB86659FD93))


def threshold(p):
    if p <= 0:
        return 0
    if p >= 1:
        return 1 << 53
    return int(np.floor(p * float(1 << 53)))


def noisy(labels, eta, seed, s, f):
    y = np.asarray(labels, dtype=np.int64).ravel()
    key = counter_hash(seed, s, f, 0x6173796D6E6F6973)
    v = np.arange(y.size, dtype=np.uint64)
    with np.errstate(over="ignore"):
        r = mix64(key + (v + np.uint64(1)) * np.uint64(0x9E3779B97F4A7C15))
    u = (r >> np.uint64(11)).astype(np.int64)  # 53 bits: fits
    hi = (mix64(r ^ np.uint64(0xD1B54A32D192ED03)) >> np.uint64(32)).astype(np.int64)
    k = (hi * 19) >> 32
    out = y.copy()
    empty = (y == 0) & (u < threshold(1e-3 * eta))
    out[empty] = 1 + k[empty]
    occ = (y > 0) & (y < 255) & (u < threshold(eta))
    out[occ] = np.where(k[occ] < y[occ], k[occ], k[occ] + 1)
    return out


def main():
    if sys.argv[1] == "--draws":
        seed, s, f = (int(a) for a in sys.argv[2:5])
        eta, n = float(sys.argv[5]), int(sys.argv[6])
        y = np.arange(n) % 21
        y[y == 20] = 255
        print(" ".join(str(int(x)) for x in noisy(y, eta, seed, s, f)))
        return 0
    import occnl_pack

    pack = occnl_pack.Pack(sys.argv[1])
    variant, seq, frame = sys.argv[2], sys.argv[3], int(sys.argv[4])
    recipe = pack.manifest["recipe"]
    if recipe["rng"] != "occnl-asym-splitmix64-v1":
        print("oracle: pack RNG is %s" % recipe["rng"], file=sys.stderr)
        return 2
    rate = [v for v in recipe["variants"] if v["name"] == variant][0]["rate"]
    clean, _ = pack.frame("refined", seq, frame)
    got, _ = pack.frame(variant, seq, frame)
    want = noisy(clean, rate, recipe["seed"], int(seq), frame)
    bad = np.flatnonzero(want != got.ravel().astype(np.int64))
    changed = int(np.count_nonzero(want != clean.ravel()))
    print("oracle: %d voxels, %d changed by the noise, %d disagree" % (want.size, changed, bad.size))
    if bad.size:
        i = int(bad[0])
        print("oracle: first at voxel %d: clean %d, want %d, pack %d"
              % (i, int(clean.ravel()[i]), int(want[i]), int(got.ravel()[i])), file=sys.stderr)
        return 1
    return 0 if changed > 0 else 3


if __name__ == "__main__":
    sys.exit(main())
