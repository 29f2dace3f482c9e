"""NumPy baseline of one intent-filter step, written the way the paper's
NumPy implementation works: whole-array operations over the particles.

It implements the same steps as the Rust filter (shared/intent):
process model (random walk of the shape, min-separation check), push
likelihood over one increment or a directional likelihood, normalised
weights and goal posterior, systematic resampling, and the per-goal floor.

Run as a bench server: reads `N K SAMPLES REPEATS` lines on stdin and prints
one JSON line of timings per request, so the Rust bench can time both
implementations side by side in one run.
"""

import json
import sys
import time

import numpy as np

KAPPA_P, KAPPA_D = 10.0, 30.0
SIGMA_D = np.deg2rad(35.0)
EPS_D = 0.05
SIGMA_THETA, SIGMA_R = np.deg2rad(6.0), 0.05
R_MIN, MIN_SEP = 0.1, np.deg2rad(20.0)
FLOOR_M = 5
N_TAU = 5.0 * 120.0


def separation(t1, t2):
    d = np.abs(t1 - t2)
    return np.minimum(d, np.pi - d)


class Filter:
    def __init__(self, n, goals, rng):
        self.rng = rng
        self.goals = goals
        k = len(goals)
        self.goal = rng.integers(0, k, n)
        self.theta1 = rng.uniform(0, np.pi, n)
        s = rng.uniform(MIN_SEP, np.pi - MIN_SEP, n)
        self.theta2 = np.mod(self.theta1 + s, np.pi)
        self.r = rng.uniform(R_MIN, 1.0, n)
        self.varsigma = 0.5  # mid-push: the process model is active

    def matrices(self):
        """A = V diag(-1, -1/r) V^-1 for every particle, shape (N, 2, 2)."""
        n = self.theta1.size
        v = np.empty((n, 2, 2))
        v[:, 0, 0] = np.cos(self.theta1)
        v[:, 1, 0] = np.sin(self.theta1)
        v[:, 0, 1] = np.cos(self.theta2)
        v[:, 1, 1] = np.sin(self.theta2)
        d = np.zeros((n, 2, 2))
        d[:, 0, 0] = -1.0
        d[:, 1, 1] = -1.0 / self.r
        return v @ d @ np.linalg.inv(v)

    def diffuse(self):
        k = 1.0 - self.varsigma
        n = self.theta1.size
        t1 = np.mod(self.theta1 + self.rng.normal(0, k * SIGMA_THETA, n), np.pi)
        t2 = np.mod(self.theta2 + self.rng.normal(0, k * SIGMA_THETA, n), np.pi)
        r = np.clip(self.r + self.rng.normal(0, k * SIGMA_R, n), R_MIN, 1.0)
        ok = separation(t1, t2) >= MIN_SEP
        self.theta1 = np.where(ok, t1, self.theta1)
        self.theta2 = np.where(ok, t2, self.theta2)
        self.r = np.where(ok, r, self.r)

    def push_log_likelihood(self, x, v):
        a = self.matrices()
        dx = x[None, :, :] - self.goals[self.goal][:, None, :]  # (N, T, 2)
        pred = np.einsum("nij,ntj->nti", a, dx)
        pn = np.linalg.norm(pred, axis=2)
        vn = np.linalg.norm(v, axis=1)[None, :]
        dot = np.einsum("nti,ti->nt", pred, v)
        ok = (pn >= 1e-6) & (vn >= 1e-6)
        cos = np.where(ok, dot / np.where(ok, pn * vn, 1.0), 0.0)
        return KAPPA_P / N_TAU * cos.sum(axis=1)

    def direction_log_likelihood(self, d_cmd, pos, heading):
        rel = self.goals[self.goal] - pos
        alpha = heading - np.arctan2(rel[:, 1], rel[:, 0])  # positive to the right
        alpha = np.mod(alpha + np.pi, 2 * np.pi) - np.pi
        da = np.mod(np.arctan2(d_cmd[1], d_cmd[0]) - alpha + np.pi, 2 * np.pi) - np.pi
        gamma = np.maximum(np.exp(-(da**2) / (2 * SIGMA_D**2)), EPS_D)
        return gamma * np.log(KAPPA_D)

    def finish(self, log_w):
        w = np.exp(log_w - log_w.max())
        w /= w.sum()
        k = len(self.goals)
        posterior = np.bincount(self.goal, weights=w, minlength=k)
        best_goal = int(np.argmax(posterior))
        on_goal = np.flatnonzero(self.goal == best_goal)
        best = on_goal[np.argmax(w[on_goal])]
        # Systematic resampling.
        n = w.size
        positions = (self.rng.random() + np.arange(n)) / n
        idx = np.minimum(np.searchsorted(np.cumsum(w), positions), n - 1)
        self.goal, self.theta1, self.theta2, self.r = (
            self.goal[idx], self.theta1[idx], self.theta2[idx], self.r[idx])
        # The floor: goals under m particles take particles from the largest.
        counts = np.bincount(self.goal, minlength=k)
        for g in np.flatnonzero(counts < FLOOR_M):
            need = FLOOR_M - counts[g]
            donor = int(np.argmax(counts))
            take = self.rng.choice(np.flatnonzero(self.goal == donor), need, replace=False)
            self.goal[take] = g
            self.theta1[take] = self.rng.uniform(0, np.pi, need)
            s = self.rng.uniform(MIN_SEP, np.pi - MIN_SEP, need)
            self.theta2[take] = np.mod(self.theta1[take] + s, np.pi)
            self.r[take] = self.rng.uniform(R_MIN, 1.0, need)
            counts = np.bincount(self.goal, minlength=k)
        return posterior, best

    def push_step(self, x, v):
        self.diffuse()
        return self.finish(self.push_log_likelihood(x, v))

    def direction_step(self, d_cmd, pos, heading):
        self.diffuse()
        return self.finish(self.direction_log_likelihood(d_cmd, pos, heading))


def goals_on_circle(k):
    a = 2 * np.pi * np.arange(k) / k
    return np.stack([3 * np.cos(a), 3 * np.sin(a)], axis=1)


def time_request(n, k, samples, repeats):
    rng = np.random.default_rng(7)
    f = Filter(n, goals_on_circle(k), rng)
    t = np.arange(samples) / 120.0
    v = np.tile([0.3, -0.1], (samples, 1))
    x = np.stack([0.3 * t, -0.1 * t], axis=1)
    d_cmd, pos = np.array([0.0, 1.0]), np.zeros(2)

    def best_of(fn):
        fn()  # warm-up
        times = []
        for _ in range(repeats):
            t0 = time.thread_time()
            fn()
            times.append(time.thread_time() - t0)
        return float(np.median(times))

    return {
        "n": n,
        "push_s": best_of(lambda: f.push_step(x, v)),
        "direction_s": best_of(lambda: f.direction_step(d_cmd, pos, 0.0)),
        "numpy": np.__version__,
    }


def main():
    for line in sys.stdin:
        if not line.strip():
            continue
        n, k, samples, repeats = (int(w) for w in line.split())
        print(json.dumps(time_request(n, k, samples, repeats)), flush=True)


if __name__ == "__main__":
    main()
