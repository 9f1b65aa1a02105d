"""Benchmarks of the analysis chain, printed side by side in one run.

    python bench/bench_analysis.py            # full figures (~1 min)
    python bench/bench_analysis.py --quick    # smaller sizes, for a smoke test

1. VMD of 400,000 samples, K = 5, 500 sweeps (``max_iter=501``, ``tol`` tiny so that no early stop):
   analysis.vmd (time; peak memory in a fresh subprocess: tracemalloc peak of the arrays and the rise
   of the peak RSS over the interpreter's baseline) beside vmdpy (not run at this size: its
   ``u_hat_plus`` alone is 500 x 2N x K complex) and beside a straight numpy port of vmdpy that keeps
   two iterates (timed on a few sweeps and scaled to 500; its peak memory measured the same way).
   vmdpy itself is timed beside analysis.vmd at N = 20,000.
2. LE (Rosenstein) + CD (Grassberger-Procaccia) of one 4,000-sample signal: analysis.chaos beside nolds
   on the same signal and settings (emb_dim 3, lag 1, fit 'poly').
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


# ------------------------------------------------------------------------------------------
def test_signal(n, fs=100_000.0, seed=0):
    """Gear-like vibration: mesh harmonics of a 24.7 Hz, 19-tooth pinion, a resonance, white noise."""
    t = np.arange(n) / fs
    theta = 2 * np.pi * 24.7 * t
    x = (np.cos(19 * theta) + 0.5 * np.cos(38 * theta)) * (1 + 0.3 * np.exp(
        -0.5 * ((np.mod(theta, 2 * np.pi) - 1) / 0.05) ** 2)) + 0.2 * np.sin(2 * np.pi * 3100 * t)
    return x + 0.5 * np.random.default_rng(seed).standard_normal(n)


def vmd_numpy_two_iterates(f, alpha, tau, K, DC, init, tol, max_iter):
    """vmdpy.VMD line by line in numpy, but keeping only two iterates (the 'straight port')."""
    if len(f) % 2:
        f = f[:-1]
    ltemp = len(f) // 2
    fMirr = np.append(np.flip(f[:ltemp], axis=0), f)
    fMirr = np.append(fMirr, np.flip(f[-ltemp:], axis=0))
    T = len(fMirr)
    t = np.arange(1, T + 1) / T
    freqs = t - 0.5 - (1 / T)
    Alpha = alpha * np.ones(K)
    f_hat_plus = np.fft.fftshift(np.fft.fft(fMirr))
    f_hat_plus[:T // 2] = 0
    omega = np.zeros(K)
    if init == 1:
        omega = 0.5 / K * np.arange(K)
    lam = np.zeros(T, dtype=complex)
    u_old = np.zeros((T, K), dtype=complex)
    u_new = np.zeros((T, K), dtype=complex)
    sum_uk = 0
    uDiff = tol + np.spacing(1)
    n = 0
    while uDiff > tol and n < max_iter - 1:
        sum_uk = u_old[:, K - 1] + sum_uk - u_old[:, 0]
        u_new[:, 0] = (f_hat_plus - sum_uk - lam / 2) / (1.0 + Alpha[0] * (freqs - omega[0]) ** 2)
        om_new = omega.copy()
        if not DC:
            p = np.abs(u_new[T // 2:T, 0]) ** 2
            om_new[0] = np.dot(freqs[T // 2:T], p) / np.sum(p)
        for k in range(1, K):
            sum_uk = u_new[:, k - 1] + sum_uk - u_old[:, k]
            u_new[:, k] = (f_hat_plus - sum_uk - lam / 2) / (1 + Alpha[k] * (freqs - omega[k]) ** 2)
            p = np.abs(u_new[T // 2:T, k]) ** 2
            om_new[k] = np.dot(freqs[T // 2:T], p) / np.sum(p)
        lam = lam + tau * (np.sum(u_new, axis=1) - f_hat_plus)
        n += 1
        d = u_new - u_old
        uDiff = np.abs(np.spacing(1) + (1 / T) * np.sum(d * np.conj(d)))
        u_old, u_new = u_new, u_old
        omega = om_new
    return u_old, omega, n


# ------------------------------------------------------------------------------------------
def _rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # Linux: kB


def child(kind, n, iters):
    """Run one measurement in this (fresh) process; print a JSON line."""
    import tracemalloc

    from cemg.analysis.vmd import vmd

    x = test_signal(n)
    vmd(x[:2000], 100_000.0, K=5)           # compile / load the cached kernel before measuring
    base = _rss_mb()
    tracemalloc.start()
    t0 = time.perf_counter()
    if kind == "ours":
        r = vmd(x, 100_000.0, K=5, alpha=2000.0, tol=1e-30, max_iter=iters + 1)
        sweeps = r.n_iter
    else:
        _, _, sweeps = vmd_numpy_two_iterates(x, 2000.0, 0.0, 5, False, 1, 1e-30, iters + 1)
    el = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(json.dumps(dict(kind=kind, n=n, sweeps=sweeps, seconds=el, tracemalloc_peak_mb=peak / 1e6,
                          rss_base_mb=base, rss_peak_mb=_rss_mb())))


def run_child(kind, n, iters):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, __file__, "--child", kind, "--n", str(n), "--iters", str(iters)],
                         capture_output=True, text=True, env=env, cwd=str(ROOT), check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_vmd(n, iters, numpy_iters, small_n):
    from vmdpy import VMD

    from cemg.analysis.vmd import vmd

    print(f"\n== VMD: N = {n:,} samples, K = 5, {iters} sweeps (alpha 2000, tau 0, init 1) ==")
    ours = run_child("ours", n, iters)
    port = run_child("numpy", n, numpy_iters)
    port_500 = port["seconds"] / port["sweeps"] * iters
    T = 2 * (n - n % 2)
    vmdpy_gb = (500 * T * 5 * 16 + 500 * T * 16 + 500 * 5 * 8) / 2 ** 30
    print(f"{'':34s}{'time (s)':>14s}{'tracemalloc peak':>18s}{'RSS rise / peak':>20s}")
    print(f"{'analysis.vmd (numba, half spectra)':34s}{ours['seconds']:14.2f}"
          f"{ours['tracemalloc_peak_mb']:15.0f} MB"
          f"{ours['rss_peak_mb'] - ours['rss_base_mb']:9.0f} / {ours['rss_peak_mb']:.0f} MB")
    print(f"{'numpy port, two iterates':34s}{port_500:14.1f}{port['tracemalloc_peak_mb']:15.0f} MB"
          f"{port['rss_peak_mb'] - port['rss_base_mb']:9.0f} / {port['rss_peak_mb']:.0f} MB"
          f"   (timed on {port['sweeps']} sweeps: {port['seconds']:.2f} s, scaled to {iters})")
    print(f"{'vmdpy 0.2':34s}{'not run':>14s}{'':18s}   needs {vmdpy_gb:.1f} GiB (every iterate kept)")
    print(f"speed-up over the numpy port: {port_500 / ours['seconds']:.0f}x;  "
          f"{ours['sweeps']} sweeps done")

    x = test_signal(small_n)
    vmd(x[:2000], 100_000.0, K=5)
    t0 = time.perf_counter()
    u_ref, _, om_ref = VMD(x, 2000.0, 0.0, 5, 0, 1, 1e-7)
    t_ref = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = vmd(x, 100_000.0, K=5, alpha=2000.0, tol=1e-7, init=1)
    t_ours = time.perf_counter() - t0
    err = np.max(np.abs(r.modes - u_ref)) / np.max(np.abs(u_ref))
    print(f"at N = {small_n:,} ({r.n_iter} sweeps, vmdpy's tol 1e-7): vmdpy {t_ref:.2f} s, "
          f"analysis.vmd {t_ours:.3f} s, max relative difference {err:.1e}")


def bench_chaos(n):
    import warnings

    import nolds

    from cemg.analysis.chaos import correlation_dimension, lyapunov_exponent, mean_period
    from cemg.analysis.tsa import tsa

    x_long = test_signal(400_000, seed=1)
    sig = tsa(x_long, 100_000.0, shaft_freq=24.7, points_per_rev=n).average   # one TSA revolution
    min_tsep = mean_period(sig)
    print(f"\n== LE + CD of one {n:,}-sample signal (a TSA revolution; emb_dim 3, lag 1, "
          f"min_tsep {min_tsep}, trajectory_len 20, default radii, fit 'poly') ==")
    t0 = time.perf_counter()
    lyapunov_exponent(sig)
    correlation_dimension(sig)
    first = time.perf_counter() - t0
    reps = 5
    t0 = time.perf_counter()
    for _ in range(reps):
        le = lyapunov_exponent(sig)
    t_le = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    for _ in range(reps):
        cd = correlation_dimension(sig)
    t_cd = (time.perf_counter() - t0) / reps
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t0 = time.perf_counter()
        le_ref = nolds.lyap_r(sig, emb_dim=3, lag=1, min_tsep=min_tsep, trajectory_len=20, fit="poly")
        t_le_ref = time.perf_counter() - t0
        t0 = time.perf_counter()
        cd_ref = nolds.corr_dim(sig, 3, lag=1, fit="poly")
        t_cd_ref = time.perf_counter() - t0
    print(f"{'':22s}{'LE (s)':>10s}{'CD (s)':>10s}{'LE + CD (s)':>13s}{'LE':>14s}{'CD':>10s}")
    print(f"{'analysis.chaos':22s}{t_le:10.3f}{t_cd:10.3f}{t_le + t_cd:13.3f}{le:14.6f}{cd:10.6f}")
    print(f"{'nolds 0.6.2':22s}{t_le_ref:10.3f}{t_cd_ref:10.3f}{t_le_ref + t_cd_ref:13.3f}"
          f"{le_ref:14.6f}{cd_ref:10.6f}")
    print(f"(first call incl. loading the compiled kernels: {first:.2f} s); speed-up "
          f"{(t_le_ref + t_cd_ref) / (t_le + t_cd):.0f}x; |dLE| = {abs(le - le_ref):.1e}, "
          f"|dCD| = {abs(cd - cd_ref):.1e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes (smoke test)")
    ap.add_argument("--child", choices=["ours", "numpy"], help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, default=400_000)
    ap.add_argument("--iters", type=int, default=500)
    a = ap.parse_args(argv)
    if a.child:
        child(a.child, a.n, a.iters)
        return
    import platform
    print(f"python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} CPUs, "
          f"{platform.processor() or platform.machine()}; single-threaded")
    if a.quick:
        bench_vmd(40_000, 50, 5, 4000)
        bench_chaos(1000)
    else:
        bench_vmd(a.n, a.iters, 10, 20_000)
        bench_chaos(4000)


if __name__ == "__main__":
    main()
