#!/usr/bin/env python3
"""RSS of every process of a `cogmap run`, sampled from /proc, and the growth report (soak).

  soak_rss.py sample --pid LAUNCHER --out RUN_OUT --csv RSS.csv --phase NAME [--interval S]
      Every S seconds until LAUNCHER exits: VmRSS of the launcher and of each child (named by
      its --name), with the stored places so far (views = highest view_id + 1 in trace.csv,
      vertices = highest vertex + 1) and the newest frame in trace.csv.
  soak_rss.py loop --dataset D --to DIR --frames N
      DIR: a KITTI folder of N frames that plays D forwards, backwards, forwards... (symlinks;
      times at D's own rate; no poses.txt), for free-running runs longer than D.
  soak_rss.py shm --before LIST
      The /dev/shm entries that are not in LIST (one name a line) and that no process has
      open or mapped: what dead processes left behind. Prints them and a count line.
  soak_rss.py report --csv RSS.csv [--warmup-frac F] [--max-other-mb M] [--map REGIONS]
      Per phase and region: RSS after the warm-up and at the end (medians of the first and last
      tenth of the samples: a transient peak is not growth), the growth over the second half,
      the growth per stored place (KB per view, per experience-map vertex) and per 1000 input
      frames, and the peak. The map regions (--map, default localview, hd,
      grid*, expmap, bvc) may grow with the map; any other region that grows more than M MB
      over the second half of a phase fails the report (exit 1).
"""
import argparse
import csv
import fnmatch
import os
import sys
import time


def proc_children(ppid):
    kids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        # The command may hold spaces and parentheses: the fields start after the last ')'.
        fields = stat[stat.rfind(")") + 2:].split()
        if int(fields[1]) == ppid and fields[0] != "Z":
            kids.append(int(entry))
    return kids


def proc_name(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            argv = f.read().split(b"\0")
    except OSError:
        return None
    argv = [a.decode(errors="replace") for a in argv if a]
    if "--name" in argv[:-1]:
        return argv[argv.index("--name") + 1]
    return os.path.basename(argv[0]) if argv else None


def proc_rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


class TraceTail:
    """Reads trace.csv as it grows (whole lines only) and keeps the map's size so far."""

    def __init__(self, path):
        self.path, self.offset, self.rest = path, 0, b""
        self.frame = self.views = self.vertices = 0
        self.cols = None

    def poll(self):
        try:
            with open(self.path, "rb") as f:
                f.seek(self.offset)
                data = f.read()
        except OSError:
            return
        self.offset += len(data)
        lines = (self.rest + data).split(b"\n")
        self.rest = lines.pop()
        for line in lines:
            row = line.decode(errors="replace").split(",")
            if self.cols is None:
                self.cols = {name: i for i, name in enumerate(row)}
                continue
            try:
                self.frame = max(self.frame, int(row[self.cols["frame"]]))
                self.views = max(self.views, int(row[self.cols["view_id"]]) + 1)
                self.vertices = max(self.vertices, int(row[self.cols["vertex"]]) + 1)
            except (KeyError, IndexError, ValueError):
                continue


def sample(args):
    trace = TraceTail(os.path.join(args.out, "trace.csv"))
    new_file = not os.path.exists(args.csv)
    t0 = time.monotonic()
    with open(args.csv, "a", newline="") as f:
        w = csv.writer(f)
        if new_file:
            w.writerow(["phase", "t_s", "region", "pid", "rss_kb", "frame", "views", "vertices"])
        while os.path.exists(f"/proc/{args.pid}"):
            trace.poll()
            t = round(time.monotonic() - t0, 2)
            for pid in [args.pid] + proc_children(args.pid):
                name, rss = proc_name(pid), proc_rss_kb(pid)
                if name and rss is not None:
                    w.writerow([args.phase, t, name, pid, rss, trace.frame, trace.views,
                                trace.vertices])
            f.flush()
            time.sleep(args.interval)


def median(xs):
    xs = sorted(xs)
    return xs[len(xs) // 2]


def report(args):
    rows = list(csv.DictReader(open(args.csv)))
    map_patterns = args.map.split(",")
    failed = False
    for phase in dict.fromkeys(r["phase"] for r in rows):
        prows = [r for r in rows if r["phase"] == phase]
        t_end = max(float(r["t_s"]) for r in prows)
        t_warm = args.warmup_frac * t_end
        last = prows[-1]
        print(f"{phase}: {t_end:.0f} s sampled, last frame {last['frame']}, "
              f"{last['views']} views, {last['vertices']} vertices; growth from t = {t_warm:.0f} s: "
              f"median RSS of the last tenth minus the first tenth of the samples")
        print(f"  {'region':<10} {'MB@warm':>8} {'MB@end':>8} {'growth':>8} {'2nd half':>8}"
              f" {'KB/view':>8}"
              f"{'KB/vertex':>9} {'KB/1k fr':>9} {'MB peak':>8}  verdict")
        for region in sorted(dict.fromkeys(r["region"] for r in prows)):
            # One pid: a region restarted by recovery is measured over its last life.
            rr = [r for r in prows if r["region"] == region]
            rr = [r for r in rr if r["pid"] == rr[-1]["pid"]]
            warm = [r for r in rr if float(r["t_s"]) >= t_warm] or rr[-1:]
            rss = [int(r["rss_kb"]) for r in warm]
            tenth = max(1, len(warm) // 10)
            mid = len(warm) // 2
            first_mb, end_mb = median(rss[:tenth]) / 1024, median(rss[-tenth:]) / 1024
            mid_mb = median(rss[mid:mid + tenth]) / 1024
            grow_mb, late_mb = end_mb - first_mb, end_mb - mid_mb

            def per(col):  # KB per unit of col, over the same windows
                d = median([int(r[col]) for r in warm[-tenth:]]) - median(
                    [int(r[col]) for r in warm[:tenth]])
                return grow_mb * 1024 / d if d > 0 else float("nan")
            is_map = any(fnmatch.fnmatch(region, p) for p in map_patterns)
            verdict = "map" if is_map else "ok"
            # A step to a new plateau (the allocator's high-water mark) is not a leak: only what
            # still grows over the second half counts.
            if not is_map and late_mb > args.max_other_mb:
                verdict, failed = f"GROWS (> {args.max_other_mb} MB in the 2nd half)", True
            print(f"  {region:<10} {first_mb:8.1f} {end_mb:8.1f} {grow_mb:+8.1f} {late_mb:+8.1f}"
                  f" {per('views'):8.1f} {per('vertices'):9.1f} {per('frame') * 1000:9.0f}"
                  f" {max(rss) / 1024:8.1f}  {verdict}")
    return 1 if failed else 0


def make_loop(args):
    src = os.path.abspath(args.dataset)
    left = "image_0" if os.path.isdir(os.path.join(src, "image_0")) else "image_l"
    right = "image_1" if os.path.isdir(os.path.join(src, "image_1")) else "image_r"
    names = sorted(os.listdir(os.path.join(src, left)))
    n = len(names)
    with open(os.path.join(src, "times.txt")) as f:
        times = [float(x) for x in f.read().split()]
    period = (times[-1] - times[0]) / (len(times) - 1) if len(times) > 1 else 0.1
    order = list(range(n)) + list(range(n - 2, 0, -1))  # one forward-and-back cycle
    for side in (left, right):
        os.makedirs(os.path.join(args.to, side), exist_ok=True)
    for i in range(args.frames):
        k = order[i % len(order)]
        for side in (left, right):
            dst = os.path.join(args.to, side, f"{i:06d}.png")
            if not os.path.lexists(dst):
                os.symlink(os.path.join(src, side, names[k]), dst)
    with open(os.path.join(args.to, "times.txt"), "w") as f:
        f.writelines(f"{i * period:.6e}\n" for i in range(args.frames))
    with open(os.path.join(src, "calib.txt")) as fi, open(os.path.join(args.to, "calib.txt"), "w") as fo:
        fo.write(fi.read())
    print(f"{args.to}: {args.frames} frames of {src} ({n}) forwards and back, {1 / period:g} Hz")
    return 0


def open_shm_files():
    """Every /dev/shm path some process has open or mapped."""
    used = set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            for fd in os.listdir(f"/proc/{entry}/fd"):
                try:
                    target = os.readlink(f"/proc/{entry}/fd/{fd}")
                except OSError:
                    continue
                if target.startswith("/dev/shm/"):
                    used.add(target[len("/dev/shm/"):])
            with open(f"/proc/{entry}/maps") as f:
                for line in f:
                    i = line.find("/dev/shm/")
                    if i >= 0:
                        used.add(line[i + len("/dev/shm/"):].split()[0])
        except OSError:
            continue
    return used


def shm_left(args):
    before = set(open(args.before).read().split())
    used = open_shm_files()
    left = sorted(set(os.listdir("/dev/shm")) - before - used)
    size = 0
    for name in left:
        try:
            st = os.stat(os.path.join("/dev/shm", name))
            size += st.st_blocks * 512
        except OSError:
            pass
        print(f"  left behind: /dev/shm/{name}")
    print(f"shm: {len(left)} entries left behind ({size / 2**20:.1f} MB on disk)")
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("sample")
    s.add_argument("--pid", type=int, required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--csv", required=True)
    s.add_argument("--phase", required=True)
    s.add_argument("--interval", type=float, default=2.0)
    lp = sub.add_parser("loop")
    lp.add_argument("--dataset", required=True)
    lp.add_argument("--to", required=True)
    lp.add_argument("--frames", type=int, required=True)
    sh = sub.add_parser("shm")
    sh.add_argument("--before", required=True)
    r = sub.add_parser("report")
    r.add_argument("--csv", required=True)
    r.add_argument("--warmup-frac", type=float, default=0.2)
    r.add_argument("--max-other-mb", type=float, default=8.0)
    r.add_argument("--map", default="localview,hd,grid*,expmap,bvc")
    args = p.parse_args()
    if args.cmd == "sample":
        sample(args)
        return 0
    if args.cmd == "loop":
        return make_loop(args)
    if args.cmd == "shm":
        return shm_left(args)
    return report(args)


if __name__ == "__main__":
    sys.exit(main())
