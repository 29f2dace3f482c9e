#!/usr/bin/env python3
"""tools/soak.sh's two halves (standard library only, plus supervisor's own
XML-RPC transport from HINT's venv):

  soak.py sample --run-dir D --domain X --conf C [--kills N --minutes M --seed S]
      every 5 s until SIGTERM: each supervised process's resident memory, CPU
      and open files, the run's log and checkpoint sizes, the domain's
      shared-memory files -> D/samples.csv; the kills (kill -9 of a random
      service at random moments) -> D/kills.csv
  soak.py report --run-dir D [--max-rss-growth-mb MB]
      D/trials.json and D/samples.csv -> D/summary.json, D/summary.md and
      SVG plots; exit 1 on a stalled trial, memory growth past the bound, or
      shared memory left behind.
"""

import argparse
import csv
import json
import os
import random
import signal
import statistics
import sys
import time
import xmlrpc.client

PERIOD_S = 5.0
KILLABLE = ["filter", "push", "radio", "attention"]
TICKS = os.sysconf("SC_CLK_TCK")


def supervisor_proxy(run_dir):
    from supervisor import xmlrpc as supervisor_xmlrpc

    sock = os.path.join(run_dir, "supervisor.sock")
    transport = supervisor_xmlrpc.SupervisorTransport(None, None, "unix://" + sock)
    return xmlrpc.client.ServerProxy("http://127.0.0.1", transport=transport)


def proc_numbers(pid):
    """(rss_kb, cpu_ticks, open_files) of a live pid, else None."""
    try:
        with open(f"/proc/{pid}/status") as f:
            rss = next(int(l.split()[1]) for l in f if l.startswith("VmRSS:"))
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        ticks = int(fields[11]) + int(fields[12])  # utime + stime
        fds = len(os.listdir(f"/proc/{pid}/fd"))
        return rss, ticks, fds
    except (OSError, StopIteration, ValueError, IndexError):
        return None


def folder_bytes(path):
    total = 0
    for root, _, files in os.walk(path):
        for name in files:
            try:
                total += os.path.getsize(os.path.join(root, name))
            except OSError:
                pass
    return total


def shm_files(domain):
    """The domain's files in /dev/shm and iceoryx2's root (hint_<domain>_...)."""
    n = 0
    for folder in ["/dev/shm", "/tmp/iceoryx2"]:
        for root, _, files in os.walk(folder):
            n += sum(1 for f in files if domain in f or domain in root)
    return n


def sample(args):
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    rng = random.Random(args.seed)
    span = max(args.minutes * 60.0 - 120.0, 1.0)
    kill_at = sorted(60.0 + rng.random() * span for _ in range(args.kills))
    t0 = time.monotonic()
    last_ticks = {}
    samples = open(os.path.join(args.run_dir, "samples.csv"), "w", newline="")
    kills = open(os.path.join(args.run_dir, "kills.csv"), "w", newline="")
    out = csv.writer(samples)
    out.writerow(["t_s", "what", "pid", "rss_kb", "cpu_pct", "open_files", "bytes"])
    kout = csv.writer(kills)
    kout.writerow(["t_s", "program", "pid"])
    ckpt = os.path.join(args.run_dir, "state", "hint-filter.ckpt")
    while not stop:
        t = time.monotonic() - t0
        try:
            # A new connection each time: one that failed (supervisord not
            # up yet) stays unusable.
            infos = supervisor_proxy(args.run_dir).supervisor.getAllProcessInfo()
        except Exception:  # supervisord starting or stopping
            infos = []
        running = {i["name"]: i["pid"] for i in infos if i["statename"] == "RUNNING"}
        for name, pid in sorted(running.items()):
            nums = proc_numbers(pid)
            if nums is None:
                continue
            rss, ticks, fds = nums
            prev = last_ticks.get(pid)
            cpu = "" if prev is None else 100.0 * (ticks - prev[1]) / TICKS / (t - prev[0])
            last_ticks[pid] = (t, ticks)
            out.writerow([f"{t:.1f}", name, pid, rss, cpu if cpu == "" else f"{cpu:.1f}", fds, ""])
        out.writerow([f"{t:.1f}", "logs", "", "", "", "", folder_bytes(os.path.join(args.run_dir, "log"))])
        size = os.path.getsize(ckpt) if os.path.exists(ckpt) else 0
        out.writerow([f"{t:.1f}", "checkpoint", "", "", "", "", size])
        out.writerow([f"{t:.1f}", "shm_files", "", "", "", "", shm_files(args.domain)])
        samples.flush()
        while kill_at and kill_at[0] <= t:
            kill_at.pop(0)
            choices = [n for n in KILLABLE if n in running]
            if choices:
                name = rng.choice(choices)
                try:
                    os.kill(running[name], signal.SIGKILL)
                    kout.writerow([f"{t:.1f}", name, running[name]])
                    kills.flush()
                    print(f"t={t:.0f} s: kill -9 {name} (pid {running[name]})", flush=True)
                except OSError as e:
                    print(f"t={t:.0f} s: could not kill {name}: {e}", flush=True)
        deadline = time.monotonic() + PERIOD_S
        while not stop and time.monotonic() < deadline:
            time.sleep(0.2)


def read_samples(run_dir):
    procs = {}  # (name, pid) -> [(t, rss_kb, cpu_pct, fds)]
    extra = {}  # what -> [(t, bytes)]
    with open(os.path.join(run_dir, "samples.csv")) as f:
        for row in csv.DictReader(f):
            t = float(row["t_s"])
            if row["pid"]:
                cpu = float(row["cpu_pct"]) if row["cpu_pct"] else None
                procs.setdefault((row["what"], int(row["pid"])), []).append(
                    (t, int(row["rss_kb"]), cpu, int(row["open_files"]))
                )
            else:
                extra.setdefault(row["what"], []).append((t, int(row["bytes"])))
    return procs, extra


def read_kills(run_dir):
    path = os.path.join(run_dir, "kills.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [(float(r["t_s"]), r["program"]) for r in csv.DictReader(f)]


def svg_plot(path, title, ylabel, series, marks=(), xlabel="time (min)", points=False):
    """A line (or point) plot of {name: [(x, y)]} as SVG; `marks`: x positions of vertical ticks."""
    w, h, left, right, top, bottom = 720, 360, 70, 150, 30, 45
    xs = [x for s in series.values() for x, _ in s] or [0, 1]
    ys = [y for s in series.values() for _, y in s] or [0, 1]
    x0, x1 = min(xs), max(xs) if max(xs) > min(xs) else min(xs) + 1
    y0, y1 = min(0, min(ys)), max(ys) * 1.05 if max(ys) > 0 else 1
    sx = lambda x: left + (x - x0) / (x1 - x0) * (w - left - right)
    sy = lambda y: h - bottom - (y - y0) / (y1 - y0) * (h - top - bottom)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="18" text-anchor="middle" font-size="14">{title}</text>',
           f'<line x1="{left}" y1="{h - bottom}" x2="{w - right}" y2="{h - bottom}" stroke="black"/>',
           f'<line x1="{left}" y1="{top}" x2="{left}" y2="{h - bottom}" stroke="black"/>',
           f'<text x="{(left + w - right) / 2}" y="{h - 8}" text-anchor="middle">{xlabel}</text>',
           f'<text x="15" y="{h / 2}" transform="rotate(-90 15 {h / 2})" text-anchor="middle">{ylabel}</text>']
    for i in range(5):
        yv = y0 + (y1 - y0) * i / 4
        xv = x0 + (x1 - x0) * i / 4
        out.append(f'<text x="{left - 5}" y="{sy(yv) + 4:.1f}" text-anchor="end">{yv:.3g}</text>')
        out.append(f'<text x="{sx(xv):.1f}" y="{h - bottom + 15}" text-anchor="middle">{xv:.3g}</text>')
    for x in marks:
        out.append(f'<line x1="{sx(x):.1f}" y1="{top}" x2="{sx(x):.1f}" y2="{h - bottom}" stroke="#bbb" stroke-dasharray="3,3"/>')
    for i, (name, pts) in enumerate(sorted(series.items())):
        c = colors[i % len(colors)]
        if points:
            out += [f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="2.5" fill="{c}"/>' for x, y in pts]
        elif pts:
            d = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in pts)
            out.append(f'<polyline fill="none" stroke="{c}" stroke-width="1.5" points="{d}"/>')
        out.append(f'<text x="{w - right + 10}" y="{top + 15 * (i + 1)}" fill="{c}">{name}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out))


def report(args):
    run_dir = args.run_dir
    with open(os.path.join(run_dir, "trials.json")) as f:
        trials = json.load(f)
    procs, extra = read_samples(run_dir)
    kills = read_kills(run_dir)
    end_t = max([s[-1][0] for s in procs.values()] + [s[-1][0] for s in extra.values()], default=0.0)
    warmup_s = min(120.0, end_t / 4)

    reached = [t for t in trials if t["reached"] and not t.get("already_there")]
    gave_up = [t for t in trials if t.get("gave_up") and not t["reached"]]
    stalled = [t for t in trials if not t["reached"] and not t.get("gave_up")]
    seconds = sorted(t["seconds"] for t in reached)
    trial_summary = {
        "trials": len(trials),
        "reached": len(reached),
        "already_there": sum(1 for t in trials if t.get("already_there")),
        "gave_up": len(gave_up),
        "stalled": len(stalled),
        "interactions_mean": round(statistics.mean(t["interactions"] for t in trials), 2) if trials else None,
        "retries": sum(t.get("retries", 0) for t in trials),
        "time_to_target_median_s": round(statistics.median(seconds), 1) if seconds else None,
        "time_to_target_p90_s": round(seconds[int(0.9 * (len(seconds) - 1))], 1) if seconds else None,
        "stalled_trials": [t["trial"] + 1 for t in stalled],
        "gave_up_trials": [t["trial"] + 1 for t in gave_up],
    }

    # Per program: every pid it ran under; growth over each pid's life after its warm-up.
    programs = {}
    for (name, pid), pts in sorted(procs.items(), key=lambda kv: kv[1][0][0]):
        p = programs.setdefault(name, {"pids": 0, "rss_start_kb": pts[0][1], "growth_kb": None, "cpu": [], "fds_max": 0})
        p["pids"] += 1
        p["rss_end_kb"] = pts[-1][1]
        p["cpu"] += [c for _, _, c, _ in pts if c is not None]
        p["fds_start"] = p.get("fds_start", pts[0][3])
        p["fds_end"] = pts[-1][3]
        p["fds_max"] = max(p["fds_max"], max(f for *_, f in pts))
        start = pts[0][0]
        settled = [q for q in pts if q[0] >= start + warmup_s]
        if len(settled) >= 2 and settled[-1][0] - settled[0][0] >= warmup_s:
            g = settled[-1][1] - settled[0][1]
            p["growth_kb"] = g if p["growth_kb"] is None else max(p["growth_kb"], g)
            p["growth_window_s"] = round(settled[-1][0] - settled[0][0])
    for p in programs.values():
        cpu = p.pop("cpu")
        p["cpu_mean_pct"] = round(statistics.mean(cpu), 1) if cpu else None
        p["cpu_max_pct"] = round(max(cpu), 1) if cpu else None
        p["restarts"] = p["pids"] - 1
    last = lambda what: extra.get(what, [(0, 0)])[-1][1]
    first = lambda what: extra.get(what, [(0, 0)])[0][1]
    left = open(os.path.join(run_dir, "shm-left.txt")).read().strip() if os.path.exists(os.path.join(run_dir, "shm-left.txt")) else ""
    summary = {
        "minutes": round(end_t / 60, 1),
        "warmup_s": warmup_s,
        "trials": trial_summary,
        "processes": programs,
        "kills": [{"t_s": t, "program": n} for t, n in kills],
        "logs_bytes": {"start": first("logs"), "end": last("logs")},
        "checkpoint_bytes": {"start": first("checkpoint"), "end": last("checkpoint")},
        "shm_files": {"max": max((b for _, b in extra.get("shm_files", [])), default=0), "end": last("shm_files")},
        "shm_left_after_stop": left,
        "max_rss_growth_mb": args.max_rss_growth_mb,
        "load_average_1min_end": os.getloadavg()[0],
    }
    failures = []
    if stalled:
        failures.append(f"{len(stalled)} trial(s) lost to a stall: {trial_summary['stalled_trials']}")
    for name, p in programs.items():
        if p["growth_kb"] is not None and p["growth_kb"] > args.max_rss_growth_mb * 1024:
            failures.append(f"{name} grew {p['growth_kb'] / 1024:.1f} MB (bound {args.max_rss_growth_mb} MB)")
    if left:
        failures.append(f"shared memory left after the stop: {left}")
    if not trials:
        failures.append("no trial ran")
    summary["failures"] = failures
    with open(os.path.join(run_dir, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)

    # Plots: memory and CPU per program over time, success over time.
    by_name = lambda col: {
        name: sorted((q[0] / 60, q[col] / 1024 if col == 1 else q[col])
                     for (n, _), pts in procs.items() if n == name for q in pts if q[col] is not None)
        for name in programs
    }
    marks = [t / 60 for t, _ in kills]
    svg_plot(os.path.join(run_dir, "memory.svg"), "resident memory per process (dashed: kill -9)", "RSS (MB)", by_name(1), marks)
    svg_plot(os.path.join(run_dir, "cpu.svg"), "CPU per process (5 s means; dashed: kill -9)", "CPU (% of one core)", by_name(2), marks)
    done, ok, rate, ttt = 0, 0, [], []
    for t in trials:
        done += 1
        ok += 1 if t["reached"] else 0
        at = (t.get("started_s", 0) + t["seconds"]) / 60
        rate.append((at, 100.0 * ok / done))
        ttt.append((at, t["seconds"]))
    svg_plot(os.path.join(run_dir, "success.svg"), "trials reached, cumulative (dashed: kill -9)", "reached (%)", {"reached so far": rate}, marks)
    svg_plot(os.path.join(run_dir, "time_to_target.svg"), "time to target per trial", "s", {"trial": ttt}, marks, points=True)

    lines = [f"# Soak: {summary['minutes']} min, {len(kills)} kills", "",
             f"Trials: {len(trials)}, reached {len(reached)}, gave up {len(gave_up)}, "
             f"stalled {len(stalled)}, already there {trial_summary['already_there']}; "
             f"interactions {trial_summary['interactions_mean']} per trial, {trial_summary['retries']} cues given again; "
             f"time to target median {trial_summary['time_to_target_median_s']} s, p90 {trial_summary['time_to_target_p90_s']} s.", "",
             f"| process | restarts | RSS start → end (MB) | growth after warm-up (MB) | CPU mean / max (%) | open files start → end |",
             "|---|---|---|---|---|---|"]
    for name, p in sorted(programs.items()):
        g = "—" if p["growth_kb"] is None else f"{p['growth_kb'] / 1024:+.1f} over {p['growth_window_s']} s"
        lines.append(f"| {name} | {p['restarts']} | {p['rss_start_kb'] / 1024:.1f} → {p['rss_end_kb'] / 1024:.1f} | {g} | "
                     f"{p['cpu_mean_pct']} / {p['cpu_max_pct']} | {p['fds_start']} → {p['fds_end']} |")
    lines += ["", f"Logs {summary['logs_bytes']['start']} → {summary['logs_bytes']['end']} bytes; "
              f"checkpoint {summary['checkpoint_bytes']['end']} bytes; shared-memory files max {summary['shm_files']['max']}, "
              f"left after the stop: {left or 'none'}. Load average at the end: {summary['load_average_1min_end']:.2f}.", "",
              "Verdict: " + ("PASS" if not failures else "FAIL: " + "; ".join(failures))]
    with open(os.path.join(run_dir, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 1 if failures else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("sample")
    s.add_argument("--run-dir", required=True)
    s.add_argument("--domain", required=True)
    s.add_argument("--conf", required=True)
    s.add_argument("--kills", type=int, default=0)
    s.add_argument("--minutes", type=float, default=60)
    s.add_argument("--seed", type=int, default=1)
    r = sub.add_parser("report")
    r.add_argument("--run-dir", required=True)
    r.add_argument("--max-rss-growth-mb", type=float, default=2.0)
    args = ap.parse_args()
    if args.cmd == "sample":
        sample(args)
        return 0
    return report(args)


if __name__ == "__main__":
    sys.exit(main())
