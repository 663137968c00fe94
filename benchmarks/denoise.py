"""Wall time of the full denoising sweep: 7 bases x levels 1-10 x 3 channels x all tests.

    python benchmarks/denoise.py [--data data/raw] [--tests 10] [--samples 5000] [--repeat 3]

With ``--data`` it sweeps that dataset (e.g. the output of ``auvid simulate``), otherwise synthetic
zigzag-like tests. Reports the sweep as the stage runs it (one decomposition per basis and test,
all channels and the SURE probes batched through each PyWavelets call) with and without the
probes, and, as the reference measured in the same run, the plain way: one ``wavedec`` +
``waverec`` per basis, level, channel and test. Target: the stage's sweep under 5 s on 2 cores.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pywt

from auvid.denoise.sweep import SweepSettings, sweep
from auvid.denoise.synthetic import zigzag_channels
from auvid.denoise.thresholds import get_threshold, mad_sigma, universal_threshold
from auvid.denoise.wavelet import PAPER_BASES

CHANNELS = ["u", "v", "w"]
TARGET_S = 5.0


def load(args) -> dict[str, np.ndarray]:
    if args.data:
        from auvid.data.schema import column_array, read_dataset

        _, tables = read_dataset(args.data)
        return {n: np.stack([column_array(f, c) for c in CHANNELS]) for n, f in tables.items()}
    return {f"t{i}": zigzag_channels(n=args.samples + 97 * i, seed=i)[0] for i in range(args.tests)}


def plain_sweep(noisy: dict[str, np.ndarray], levels) -> None:
    """Reference: the textbook loop, one decomposition and reconstruction per combination."""
    thr = get_threshold("improved")
    for y in noisy.values():
        n = y.shape[1]
        for basis in PAPER_BASES:
            top = pywt.dwt_max_level(n, pywt.Wavelet(basis).dec_len)
            for level in levels:
                for row in y:
                    coeffs = pywt.wavedec(row, basis, mode="symmetric", level=min(level, top))
                    lam = universal_threshold(mad_sigma(coeffs[-1]), n)
                    pywt.waverec([coeffs[0]] + [thr(d, lam) for d in coeffs[1:]], basis,
                                 mode="symmetric")


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", help="dataset folder (default: synthetic tests)")
    ap.add_argument("--tests", type=int, default=10)
    ap.add_argument("--samples", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    noisy = load(args)
    levels = list(range(1, 11))
    samples = sum(y.shape[1] for y in noisy.values())
    print(f"denoise sweep: {len(noisy)} tests, {samples} samples per channel, "
          f"{len(PAPER_BASES)} bases x levels 1-10 x {len(CHANNELS)} channels "
          f"({'data ' + args.data if args.data else 'synthetic'}); best of {args.repeat}")
    results = {}
    for probes in (2, 0):
        s = SweepSettings(levels=levels, probes=probes)
        results[probes] = best_of(lambda s=s: sweep(noisy, CHANNELS, s), args.repeat)
        print(f"  stage sweep, {probes} SURE probes:   {results[probes]:7.3f} s")
    plain = best_of(lambda: plain_sweep(noisy, levels), args.repeat)
    print(f"  plain loop, no probes (reference): {plain:7.3f} s")
    print(f"  ratio plain / stage (no probes):   {plain / results[0]:7.2f}x")
    print(f"  ratio plain / stage (2 probes):    {plain / results[2]:7.2f}x")
    verdict = "meets" if results[2] < TARGET_S else "misses"
    print(f"  target < {TARGET_S:g} s for the stage sweep (2 probes): {verdict} "
          f"({results[2]:.2f} s; timings on a shared machine are noisy)")


if __name__ == "__main__":
    main()
