"""NumPy baselines of one intent-filter step, written the way the paper's
NumPy implementation works: whole-array operations over the particles.

Two of them: `Filter` builds A the way a NumPy filter is naturally written
(V diag(-1, -1/r) V^-1 with a batched `np.linalg.inv`, the prediction by
`einsum`); `ClosedFormFilter` is the fastest NumPy a person would write: A's
four entries in closed form from cos/sin of the angles (no `inv`, no 2x2
arrays) and the prediction as plain broadcast arithmetic. Both give the same
log-likelihoods (checked at start-up); the rest of the step is shared.

It implements the same steps as the Rust filter (shared/intent):
process model (random walk of the shape, min-separation check), push
likelihood over one increment or a directional likelihood, normalised
weights and goal posterior, systematic resampling, and the per-goal floor.

Run as a bench server: reads `N K SAMPLES REPEATS` lines on stdin and prints
one JSON line of timings per request (both baselines), so the Rust bench can
time every implementation side by side in one run.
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


class ClosedFormFilter(Filter):
    """The same filter with A in closed form and no batched 2x2 algebra."""

    def matrix_entries(self):
        """A's entries (a11, a12, a21, a22), each of shape (N,)."""
        c1, s1 = np.cos(self.theta1), np.sin(self.theta1)
        c2, s2 = np.cos(self.theta2), np.sin(self.theta2)
        inv_r = 1.0 / self.r
        inv_det = 1.0 / (c1 * s2 - s1 * c2)
        return (
            (c2 * s1 * inv_r - c1 * s2) * inv_det,
            c1 * c2 * (1.0 - inv_r) * inv_det,
            s1 * s2 * (inv_r - 1.0) * inv_det,
            (s1 * c2 - s2 * c1 * inv_r) * inv_det,
        )

    def push_log_likelihood(self, x, v):
        a11, a12, a21, a22 = (a[:, None] for a in self.matrix_entries())
        g = self.goals[self.goal]
        dx = x[None, :, 0] - g[:, 0, None]  # (N, T)
        dy = x[None, :, 1] - g[:, 1, None]
        px = a11 * dx + a12 * dy
        py = a21 * dx + a22 * dy
        pn = np.sqrt(px * px + py * py)
        vn = np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2)
        vok = vn >= 1e-6
        ux = np.where(vok, v[:, 0] / np.where(vok, vn, 1.0), 0.0)[None, :]
        uy = np.where(vok, v[:, 1] / np.where(vok, vn, 1.0), 0.0)[None, :]
        ok = pn >= 1e-6
        cos = np.where(ok, (px * ux + py * uy) / np.where(ok, pn, 1.0), 0.0)
        return KAPPA_P / N_TAU * cos.sum(axis=1)


def goals_on_circle(k):
    a = 2 * np.pi * np.arange(k) / k
    return np.stack([3 * np.cos(a), 3 * np.sin(a)], axis=1)


def push_samples(samples):
    t = np.arange(samples) / 120.0
    v = np.tile([0.3, -0.1], (samples, 1))
    x = np.stack([0.3 * t, -0.1 * t], axis=1)
    return x, v


def check_closed_form(k, samples):
    """Both baselines give the same push log-likelihood on the same particles."""
    x, v = push_samples(samples)
    f = Filter(1000, goals_on_circle(k), np.random.default_rng(3))
    c = ClosedFormFilter(1000, goals_on_circle(k), np.random.default_rng(3))
    a, b = f.push_log_likelihood(x, v), c.push_log_likelihood(x, v)
    if not np.allclose(a, b, rtol=1e-9, atol=1e-12):
        raise SystemExit(f"closed-form baseline disagrees: {np.abs(a - b).max()}")


def time_request(n, k, samples, repeats):
    check_closed_form(k, samples)
    x, v = push_samples(samples)
    d_cmd, pos = np.array([0.0, 1.0]), np.zeros(2)
    f = Filter(n, goals_on_circle(k), np.random.default_rng(7))
    c = ClosedFormFilter(n, goals_on_circle(k), np.random.default_rng(7))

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
        "closed_push_s": best_of(lambda: c.push_step(x, v)),
        "closed_direction_s": best_of(lambda: c.direction_step(d_cmd, pos, 0.0)),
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
