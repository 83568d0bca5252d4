#!/usr/bin/env python3
"""`make bench`: softstep's force kernel against the C yardsticks, side by side, as data.

For every size N of SIZES it runs, alternating, ROUNDS times each: the serial C program
(../shared/bench/ref_rk4.c on its lattice), the OpenMP C program (ref_rk4_omp.c) at every thread
count of THREADS, and `softstep bench --scene lattice-N` (the same lattice, constants, RK4 at 1 ms
and checksum) at every thread count of THREADS. The best run of each counts (the machine may be
busy with other work: the best run is the least disturbed one). It prints one line per
(N, threads) with the ratios, and appends one CSV row each to OUT (bench/results/README.md names
the columns): machine, date, commit, the load, the scene, the figures, each program's peak RSS.

Last it runs bench/stream.c, a STREAM-like copy and triad loop over arrays far larger than the
caches, at every thread count: the machine's memory bandwidth, printed beside softstep's
traffic at the largest size (the spring stream, 12 bytes a spring, and the particle arrays an
evaluation sweeps: `PARTICLE_BYTES`).

Environment: SIZES (default "10 20 40"), THREADS ("1 2"), ROUNDS (5), STEPS (steps at N = 20;
other sizes scale it by (20/N)^3 so each run does about the same work, between 10 and 600 steps:
the lattice falls 3 m to the floor in 0.78 s, and only a run that ends before softstep's walls
touch it gives the C programs' checksum, which the CSV's checksum_ok compares),
OUT (bench/results/local.csv), SOFTSTEP (target/release/softstep), REF_RK4, REF_RK4_OMP.
"""
import csv
import datetime
import json
import os
import platform
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The columns of a results CSV, in order (bench/results/README.md says what each holds; the
# `softstep figures --bench` reader names them too).
COLUMNS = [
    "date", "machine", "commit", "load", "scene", "particles", "springs", "threads", "kernel", "steps",
    "rounds", "evals_per_s", "c_evals_per_s", "omp_evals_per_s", "ratio_c", "ratio_omp",
    "peak_rss_bytes", "bytes_per_spring", "c_peak_rss_bytes", "omp_peak_rss_bytes", "checksum_ok",
]


def fail(message):
    print(f"bench: {message}", file=sys.stderr)
    sys.exit(2)


def env_list(name, default):
    raw = os.environ.get(name, default).split()
    try:
        values = [int(v) for v in raw]
    except ValueError:
        fail(f"{name}={os.environ.get(name)!r}: whole numbers separated by spaces, e.g. {name}=\"{default}\"")
    if not values or any(v < 1 for v in values):
        fail(f"{name}={os.environ.get(name)!r}: at least one number, each ≥ 1")
    return values


def env_int(name, default):
    try:
        value = int(os.environ.get(name, default))
    except ValueError:
        fail(f"{name}={os.environ.get(name)!r}: a whole number")
    if value < 1:
        fail(f"{name}={value}: must be ≥ 1")
    return value


def measured(cmd, env=None):
    """Runs `cmd` to its end; returns (stdout, its peak resident memory in bytes: the kernel's
    maximum RSS of that process, from wait4, the same measure for every program)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    out, err = proc.stdout.read(), proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        fail(f"{' '.join(cmd)} failed ({proc.returncode}): {err.strip()}")
    return out, usage.ru_maxrss * 1024


def c_program(binary, n, steps, threads=None):
    env = dict(os.environ)
    if threads is not None:
        env["OMP_NUM_THREADS"] = str(threads)
    out, rss = measured([binary, str(n), str(steps)], env)
    words = out.split()
    fields = {words[i]: words[i + 1] for i in range(len(words) - 1)}
    return {"evals": float(fields["spring_evals_per_s"]), "checksum": float(fields["checksum"]),
            "sumsq": float(fields["sumsq"]), "rss": rss}


def softstep(binary, n, steps, threads):
    cmd = [binary, "bench", "--scene", f"lattice-{n}", "--integrator", "rk4", "--steps", str(steps),
           "--threads", str(threads), "--json"]
    out, rss = measured(cmd)
    b = json.loads(out)
    return {"evals": b["spring_evals_per_second"], "checksum": b["checksum"], "sumsq": b["sumsq"],
            "rss": rss, "bench": b}


def git_commit():
    try:
        head = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short=12", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return head + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [l.split(":", 1)[1].strip() for l in f if l.startswith("model name")]
        if names:
            cpu = names[0]
    except OSError:
        pass
    return f"{platform.node()} ({cpu}, {os.cpu_count()} cores)"


# Bytes an RK4 force evaluation moves per particle besides the springs, the least it could: x and v
# read (48), the forces cleared, scattered into and finished (72), a stage's two axpy's (144: read
# y and k, write the stage, for x and v), and a quarter of the final combination (288 / 4: y read
# and written, four k's read, for x and v).
PARTICLE_BYTES = 48 + 72 + 144 + 72
SPRING_BYTES = 12


def stream(binary, threads, rounds):
    """Best copy and triad GB/s of `rounds` runs of bench/stream.c at `threads` threads."""
    runs = []
    for _ in range(rounds):
        out, _ = measured([binary, "128", "5"], dict(os.environ, OMP_NUM_THREADS=str(threads)))
        words = out.split()
        fields = {words[i]: words[i + 1] for i in range(len(words) - 1)}
        runs.append((float(fields["copy_gb_per_s"]), float(fields["triad_gb_per_s"])))
    return max(r[0] for r in runs), max(r[1] for r in runs)


def best(runs):
    return max(runs, key=lambda r: r["evals"])


def main():
    sizes = env_list("SIZES", "10 20 40")
    threads = env_list("THREADS", "1 2")
    rounds = env_int("ROUNDS", "5")
    base_steps = env_int("STEPS", "200")
    out_path = os.environ.get("OUT", os.path.join(ROOT, "bench", "results", "local.csv"))
    softstep_bin = os.environ.get("SOFTSTEP", os.path.join(ROOT, "target", "release", "softstep"))
    ref = os.environ.get("REF_RK4", os.path.join(ROOT, "..", "shared", "bench", "ref_rk4.c"))
    ref_omp = os.environ.get("REF_RK4_OMP", os.path.join(ROOT, "..", "shared", "bench", "ref_rk4_omp.c"))
    for src, var in ((ref, "REF_RK4"), (ref_omp, "REF_RK4_OMP")):
        if not os.path.isfile(src):
            fail(f"no C yardstick at {src} (set {var})")
    if not os.path.isfile(softstep_bin):
        fail(f"no softstep binary at {softstep_bin} (set SOFTSTEP, or `make bench` builds it)")
    build = os.path.join(ROOT, "target", "bench")
    os.makedirs(build, exist_ok=True)
    c_bin, omp_bin = os.path.join(build, "ref_rk4"), os.path.join(build, "ref_rk4_omp")
    subprocess.run(["cc", "-O3", "-march=native", "-o", c_bin, ref, "-lm"], check=True)
    subprocess.run(["cc", "-O3", "-march=native", "-fopenmp", "-o", omp_bin, ref_omp, "-lm"], check=True)
    stream_bin = os.path.join(build, "stream")
    subprocess.run(["cc", "-O3", "-march=native", "-fopenmp", "-o", stream_bin,
                    os.path.join(ROOT, "bench", "stream.c")], check=True)
    largest = {}

    new_file = not os.path.exists(out_path) or os.path.getsize(out_path) == 0
    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    with open(out_path, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new_file:
            writer.writeheader()
        else:
            with open(out_path) as existing:
                header = existing.readline().strip().split(",")
            if header != COLUMNS:
                fail(f"{out_path}: its header is not this script's columns ({','.join(COLUMNS)}): "
                     "move it aside or set OUT")
        for n in sizes:
            steps = min(600, max(10, round(base_steps * (20 / n) ** 3)))
            runs = {"c": [], **{("omp", t): [] for t in threads}, **{("ss", t): [] for t in threads}}
            loads = []
            for _ in range(rounds):
                loads.append(os.getloadavg()[0])
                runs["c"].append(c_program(c_bin, n, steps))
                for t in threads:
                    runs[("omp", t)].append(c_program(omp_bin, n, steps, t))
                    runs[("ss", t)].append(softstep(softstep_bin, n, steps, t))
            load = f"{min(loads):.2f}-{max(loads):.2f}"
            c = best(runs["c"])
            for t in threads:
                s, o = best(runs[("ss", t)]), best(runs[("omp", t)])
                b = s["bench"]
                same = abs(s["checksum"] - c["checksum"]) <= 1e-9 * abs(c["checksum"]) and \
                    abs(s["sumsq"] - c["sumsq"]) <= 1e-9 * abs(c["sumsq"])
                row = {
                    "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
                    "machine": machine(), "commit": git_commit(), "load": load, "scene": b["scene"],
                    "particles": b["particles"], "springs": b["springs"], "threads": t, "kernel": b["kernel"],
                    "steps": steps, "rounds": rounds, "evals_per_s": f"{s['evals']:.4e}",
                    "c_evals_per_s": f"{c['evals']:.4e}", "omp_evals_per_s": f"{o['evals']:.4e}",
                    "ratio_c": f"{s['evals'] / c['evals']:.3f}", "ratio_omp": f"{s['evals'] / o['evals']:.3f}",
                    "peak_rss_bytes": s["rss"], "bytes_per_spring": f"{s['rss'] / b['springs']:.1f}",
                    "c_peak_rss_bytes": c["rss"], "omp_peak_rss_bytes": o["rss"], "checksum_ok": str(same).lower(),
                }
                writer.writerow(row)
                f.flush()
                largest[t] = (n, b["springs"], b["particles"], s["evals"])
                one = best(runs[("ss", threads[0])])["evals"]
                print(f"lattice-{n:<3} {b['springs']:>9} springs  {t} thread{'s' if t > 1 else ' '}  "
                      f"softstep {s['evals']:.3e}/s  C {c['evals']:.3e}  OpenMP C ({t}) {o['evals']:.3e}  "
                      f"softstep/C {s['evals'] / c['evals']:.2f}  softstep/OpenMP {s['evals'] / o['evals']:.2f}  "
                      f"vs {threads[0]} thread {s['evals'] / one:.2f}  "
                      f"{s['rss'] / b['springs']:.0f} B/spring  load {load}"
                      + ("" if same else "  CHECKSUM DIFFERS FROM C"))
    print(f"rows appended to {out_path} (best of {rounds} each, RK4 at 1 ms, alternating)")
    for t in threads:
        copy, triad = stream(stream_bin, t, rounds)
        n, springs, particles, evals = largest[t]
        spring_stream = evals * SPRING_BYTES / 1e9
        total = evals * (SPRING_BYTES + PARTICLE_BYTES * particles / springs) / 1e9
        print(f"memory bandwidth, {t} thread{'s' if t > 1 else ' '}: STREAM-like copy {copy:.2f} GB/s, "
              f"triad {triad:.2f} GB/s; softstep at lattice-{n}: spring stream {spring_stream:.2f} GB/s, "
              f"with the particle arrays {total:.2f} GB/s ({total / triad:.0%} of triad), load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
