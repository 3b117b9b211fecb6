"""Peers of jmpp's Kalman filter on the CV-3D workload; driven by run.sh.

    peers.py run LIBRARY WORKLOAD.csv OUT.npy   filter with LIBRARY, save means, print JSON timing
    peers.py report WORKDIR BENCHMARKS.md NAME=RSS_KIB... COMMAND

Every library runs the same model as jmpp: A = [I I; 0 I] (dt 1), H = [I 0], Q = I6, R = I3;
a track starts from the prior x = 0, P = diag(1, 1, 1, 100, 100, 100) at step 0 (jmpp's
--prior-mean and --prior-variance), which the step-0 observation updates; then predict and
update at every step, a missing observation meaning predict only. Only the filtering is timed,
not reading the file.
"""
import csv
import json
import sys
import time

import numpy as np

DT = 1.0
A = np.block([[np.eye(3), DT * np.eye(3)], [np.zeros((3, 3)), np.eye(3)]])
H = np.hstack([np.eye(3), np.zeros((3, 3))])
Q = np.eye(6)
R = np.eye(3)
P0 = np.diag([1.0, 1.0, 1.0, 100.0, 100.0, 100.0])
TOLERANCE = 1e-9


def read_workload(path):
    """Observations as an array (tracks, steps, 3) with NaN where missing."""
    rows = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            v = [float(r[k]) if r[k] else np.nan for k in ("x", "y", "z")]
            rows.setdefault(r["track_id"], []).append(v)
    return np.array(list(rows.values()))


def run_filterpy(obs):
    from filterpy.kalman import KalmanFilter

    n, t, _ = obs.shape
    out = np.empty((n, t, 6))
    start = time.perf_counter()
    for i in range(n):
        kf = KalmanFilter(dim_x=6, dim_z=3)
        kf.F, kf.H, kf.Q, kf.R = A, H, Q, R
        kf.x, kf.P = np.zeros(6), P0.copy()
        for k in range(t):
            if k > 0:
                kf.predict()
            z = obs[i, k]
            if not np.isnan(z[0]):
                kf.update(z)
            out[i, k] = kf.x
    return out, time.perf_counter() - start


def run_simdkalman(obs):
    import simdkalman

    kf = simdkalman.KalmanFilter(
        state_transition=A, process_noise=Q, observation_model=H, observation_noise=R
    )
    # simdkalman updates its prior with the first observation, as jmpp does with a prior.
    n = obs.shape[0]
    x0 = np.zeros((n, 6))
    start = time.perf_counter()
    res = kf.compute(
        obs,
        0,
        initial_value=x0[:, :, None],
        initial_covariance=P0,
        smoothed=False,
        filtered=True,
        covariances=False,
        observations=False,
    )
    return res.filtered.states.mean, time.perf_counter() - start


def run_numpy(obs):
    """A hand-vectorised textbook filter: all tracks at once, one step at a time."""
    n, t, _ = obs.shape
    out = np.empty((n, t, 6))
    start = time.perf_counter()
    x = np.zeros((n, 6))
    p = np.broadcast_to(P0, (n, 6, 6)).copy()
    for k in range(t):
        if k > 0:
            x = x @ A.T
            p = A @ p @ A.T + Q
        z = obs[:, k]
        seen = ~np.isnan(z[:, 0])
        s = p[:, :3, :3] + R
        k_gain = np.linalg.solve(s, p[:, :3, :]).transpose(0, 2, 1)
        innov = np.where(seen[:, None], z - x[:, :3], 0.0)
        x = x + np.einsum("nij,nj->ni", k_gain, innov)
        upd = p - k_gain @ p[:, :3, :]
        p = np.where(seen[:, None, None], upd, p)
        out[:, k] = x
    return out, time.perf_counter() - start


def read_jmpp_states(path, tracks, steps):
    means = np.empty((tracks, steps, 6))
    with open(path) as f:
        for r in csv.DictReader(f):
            k = int(float(r["t"]))
            means[int(r["track_id"]), k] = [float(r[c]) for c in ("x", "y", "z", "vx", "vy", "vz")]
    return means


def main():
    cmd = sys.argv[1]
    if cmd == "run":
        lib, workload, out = sys.argv[2:5]
        obs = read_workload(workload)
        runner = {"filterpy": run_filterpy, "simdkalman": run_simdkalman, "numpy": run_numpy}[lib]
        repeat = 1 if lib == "filterpy" else 3
        best = float("inf")
        for _ in range(repeat):
            means, secs = runner(obs)
            best = min(best, secs)
        np.save(out, means)
        n, t, _ = obs.shape
        print(json.dumps({"track_updates_per_s": n * t / best, "seconds": best}))
    elif cmd == "report":
        work, doc = sys.argv[2:4]
        rss = dict(a.split("=") for a in sys.argv[4:-1])
        command = sys.argv[-1]
        jm = json.load(open(f"{work}/jmpp.json"))
        tracks, steps = jm["tracks"], jm["steps"]
        ref = read_jmpp_states(f"{work}/jmpp_states.csv", tracks, steps)
        rows = [("jmpp (axis-separated Kalman filter, 1 thread)", jm["track_updates_per_s"], rss["jmpp"], 0.0)]
        for lib, label in [
            ("filterpy", "FilterPy KalmanFilter (per track, per step)"),
            ("simdkalman", "simdkalman (vectorised across tracks)"),
            ("numpy", "hand-vectorised numpy textbook filter"),
        ]:
            timing = json.load(open(f"{work}/{lib}.json"))
            means = np.load(f"{work}/{lib}.npy")
            rel = np.abs(means - ref) / np.maximum(np.abs(ref), 1.0)
            worst = float(rel.max())
            if worst > TOLERANCE:
                sys.exit(f"{lib} disagrees with jmpp: max relative difference {worst:.3e} > {TOLERANCE:g}")
            rows.append((label, timing["track_updates_per_s"], rss[lib], worst))
        base = rows[0][1]
        lines = [
            "<!-- peers:begin (written by bench/peers/run.sh) -->",
            f"Workload: CV-3D, {tracks} tracks × {steps} steps, dt 1 s, Q = I6, R = I3, 20% of observations",
            "missing at random, random initial velocity; the same file for every library. Every track starts",
            "from the prior x = 0, P = diag(1, 1, 1, 100, 100, 100) at step 0. Every filtered state of every",
            f"peer, from the first step on, agrees with jmpp's to {TOLERANCE:g} relative (checked by the script;",
            "the largest difference is in the table). Only filtering is timed (best of 3; FilterPy: 1 run), one thread.",
            "",
            "| implementation | track-updates/s | jmpp is × faster | peak memory (RSS) | max rel. diff. to jmpp |",
            "|---|---:|---:|---:|---:|",
        ]
        for label, rate, kib, worst in rows:
            ratio = base / rate
            lines.append(
                f"| {label} | {rate:,.0f} | {ratio:,.1f} | {int(kib) / 1024:.0f} MiB | {worst:.1e} |"
            )
        lines += ["", f"Command: `{command}`", "<!-- peers:end -->"]
        block = "\n".join(lines)
        text = open(doc).read()
        begin, end = "<!-- peers:begin", "<!-- peers:end -->"
        if begin in text:
            head = text[: text.index(begin)]
            tail = text[text.index(end) + len(end):]
            text = head + block + tail
        else:
            text = text.rstrip() + "\n\n" + block + "\n"
        open(doc, "w").write(text)
        print(block)
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
