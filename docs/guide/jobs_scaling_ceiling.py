"""The machine's two-process ceiling, measured the way docs/guide/parallel.md quotes it.

Two persistent worker processes (one BLAS thread each).  Each alternation runs a
workload in one worker alone, then in both at once; the ratio is
``2 * t_alone / max(t_both)``: the throughput of two processes over one.  The CPU
inflation is the mean CPU time of a worker in the pair over its CPU time alone.
Before every run the script waits (up to ``QWAIT`` seconds) for the other
processes on the machine to use less than 0.15 of a core, and it reports the CPU
seconds they used during the measurement ("foreign"), from /proc/stat minus
this process tree's own usage.  Linux only.

Run:  python docs/guide/jobs_scaling_ceiling.py [python numpy_small numpy_big solve aft]
Env:  ALTS (alternations, default 5), QWAIT (s, default 10).
"""

import os
import resource
import statistics
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import multiprocessing as mp     # noqa: E402

import numpy as np               # noqa: E402

_HZ = os.sysconf("SC_CLK_TCK")
#: Machine quiet enough: other processes use less than this many cores.
QUIET_CORES = 0.15


def _busy():
    with open("/proc/stat") as fh:
        v = [int(x) for x in fh.readline().split()[1:]]
    return (v[0] + v[1] + v[2] + v[5] + v[6]) / _HZ


def _own():
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def wait_quiet(max_wait):
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < max_wait:
        b0, o0 = _busy(), _own()
        time.sleep(1.0)
        if _busy() - b0 - (_own() - o0) < QUIET_CORES:
            return


def w_python(reps):
    s = 0
    for _ in range(reps):
        for i in range(100000):
            s += i * i % 7
    return s


def w_numpy_small(reps):            # 32 KB arrays: in L1/L2
    a = np.random.default_rng(0).random(4096)
    b, c = a.copy(), np.empty_like(a)
    for _ in range(reps * 100):
        np.multiply(a, b, out=c)
        np.add(c, a, out=c)
        np.maximum(c, b, out=c)


def w_numpy_big(reps):              # 64 MB arrays: memory bandwidth
    a = np.random.default_rng(0).random(8_000_000)
    b, c = a.copy(), np.empty_like(a)
    for _ in range(reps):
        np.multiply(a, b, out=c)
        np.add(c, a, out=c)
        np.maximum(c, b, out=c)


def w_solve(reps):                  # batched dense solves of the chain size
    rng = np.random.default_rng(0)
    J = rng.random((250, 10, 10)) + 10 * np.eye(10)
    r = rng.random((250, 10, 1))
    for _ in range(reps * 10):
        np.linalg.solve(J, r)


def make_aft(B):                    # the AFT kernel with its Jacobian, B series
    from foilcoeffs import BumpModel
    from foilcoeffs.solvers.aft import aft
    from foilcoeffs.solvers.settings import HarmonicSettings
    model, settings = BumpModel.swanson2006(), HarmonicSettings()
    rng = np.random.default_rng(1)
    z = np.zeros((B, 9))
    z[:, 0] = 1e-4 * (1 + rng.random(B))
    z[:, 1] = 5e-5 * (0.5 + rng.random(B))
    z[:, 3:] = 2e-6 * rng.standard_normal((B, 6))

    def run(reps):
        for _ in range(reps):
            aft(model, z, settings, jacobian=True)
            aft(model, z, settings, jacobian=False)
    return run


CASES = [("python", 0, 120), ("numpy_small", 0, 2000), ("numpy_big", 0, 30), ("solve", 0, 300)] + \
    [("aft", B, max(8, 6000 // B)) for B in (64, 256, 1024, 4096)]


def _fn(name, B):
    return make_aft(B) if name == "aft" else globals()["w_" + name]


def _worker(conn):
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)
    cache = {}
    while (msg := conn.recv()) is not None:
        name, B, reps = msg
        if (name, B) not in cache:
            cache[(name, B)] = _fn(name, B)
        t, c = time.perf_counter(), time.process_time()
        cache[(name, B)](reps)
        conn.send((time.perf_counter() - t, time.process_time() - c))


def main(selected):
    mp.set_start_method("fork")
    alts, qwait = int(os.environ.get("ALTS", "5")), float(os.environ.get("QWAIT", "10"))
    pipes = [mp.Pipe() for _ in range(2)]
    procs = [mp.Process(target=_worker, args=(p[1],)) for p in pipes]
    for p in procs:
        p.start()
    conns = [p[0] for p in pipes]
    for name, B, reps in CASES:
        if selected and name not in selected:
            continue
        for c in conns:                          # warm-up in both workers
            c.send((name, B, max(1, reps // 5)))
            c.recv()
        ratio, infl, foreign = [], [], 0.0
        for _ in range(alts):
            wait_quiet(qwait)
            b0, o0 = _busy(), _own()
            conns[0].send((name, B, reps))
            t1, u1 = conns[0].recv()
            for c in conns:
                c.send((name, B, reps))
            both = [c.recv() for c in conns]
            foreign += max(0.0, _busy() - b0 - (_own() - o0))
            ratio.append(2 * t1 / max(t for t, _ in both))
            infl.append(sum(u for _, u in both) / 2 / u1)
        print(f"{name:11s} B={B:5d}  ratio median {statistics.median(ratio):.2f} "
              f"(range {min(ratio):.2f}-{max(ratio):.2f})  CPU inflation median "
              f"{statistics.median(infl):.3f} (range {min(infl):.3f}-{max(infl):.3f})  "
              f"foreign CPU {foreign:.1f} s  load {os.getloadavg()[0]:.2f}", flush=True)
    for c in conns:
        c.send(None)
    for p in procs:
        p.join()


if __name__ == "__main__":
    main(sys.argv[1:])
