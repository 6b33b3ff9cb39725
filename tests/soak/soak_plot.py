#!/usr/bin/env python3
"""The soak's series as a PNG: matplotlib where it is installed, else gnuplot, else a small
drawing of its own (no packages: zlib and a 3x5 font).

    soak_plot.py OUT/soak.csv [OUT/soak-summary.json] OUT/soak.png

Panels: resident memory (MiB) of both processes, their open descriptors, the model's keyframes
(pd-remote's), the console's views per second. Link cuts are shaded (red: close, amber: stall),
console kills are black lines, outages nobody injected magenta.
"""
import csv
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

PANELS = [
    ("RESIDENT MEMORY MIB", [("remote_rss_mib", "REMOTE", (31, 119, 180)), ("console_rss_mib", "CONSOLE", (255, 127, 14))]),
    ("OPEN FDS", [("remote_fds", "REMOTE", (31, 119, 180)), ("console_fds", "CONSOLE", (255, 127, 14))]),
    ("KEYFRAMES", [("keyframes", "REMOTE MODEL", (44, 160, 44))]),
    ("VIEWS PER S", [("console_views_per_s", "CONSOLE", (148, 103, 189))]),
]


def series(rows, key):
    """(minutes, values, breaks): breaks[i] is true where the line must not join i-1 to i (a new
    console process, or a sample missing)."""
    xs, ys, br = [], [], []
    prev_pid = None
    missing = False
    for r in rows:
        v = r.get(key)
        pid = r.get("console_pid") if key.startswith("console") else None
        if v in (None, ""):
            missing = True
            continue
        try:
            x, y = float(r["t_s"]) / 60.0, float(v)
        except (TypeError, ValueError):
            continue
        br.append(missing or (pid is not None and prev_pid is not None and str(pid) != str(prev_pid)))
        xs.append(x)
        ys.append(y)
        prev_pid, missing = pid, False
    return xs, ys, br


def spans(faults):
    out = []
    for f in faults:
        t0 = f["t0"] / 60.0
        t1 = (f["t1"] if f.get("t1") is not None else f["t0"]) / 60.0
        out.append((f["kind"], t0, t1))
    return out


# ---------------------------------------------------------------- matplotlib
def plot_matplotlib(rows, faults, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(11, 9), sharex=True)
    for ax, (name, keys) in zip(axes, PANELS):
        for key, label, rgb in keys:
            xs, ys, br = series(rows, key)
            seg = []
            for i, (x, y) in enumerate(zip(xs, ys)):
                if br[i] and seg:
                    ax.plot(*zip(*seg), color=[c / 255 for c in rgb])
                    seg = []
                seg.append((x, y))
            if seg:
                ax.plot(*zip(*seg), color=[c / 255 for c in rgb], label=label.lower())
        for kind, t0, t1 in spans(faults):
            if kind.startswith("flap"):
                ax.axvspan(t0, t1, color="red" if kind == "flap-close" else "orange", alpha=0.2)
            else:
                ax.axvline(t0, color="black" if kind == "kill" else "magenta", lw=1)
        ax.set_ylabel(name.lower())
        ax.legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("minutes")
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    return "matplotlib"


# ---------------------------------------------------------------- gnuplot
def plot_gnuplot(rows, faults, path, title):
    d = tempfile.mkdtemp()
    try:
        data = os.path.join(d, "d.dat")
        cols = [k for _, keys in PANELS for k, _, _ in keys]
        with open(data, "w") as f:
            for r in rows:
                f.write(" ".join([str(float(r["t_s"]) / 60.0)] + [str(r.get(k)) if r.get(k) not in (None, "") else "NaN"
                                                                  for k in cols]) + "\n")
        g = [f"set terminal pngcairo size 1000,900", f"set output '{path}'", "set multiplot layout 4,1 title '" + title + "'"]
        for kind, t0, t1 in spans(faults):
            colour = {"flap-close": "#ffb0b0", "flap-stall": "#ffd080"}.get(kind)
            if colour:
                g.append(f"set object rect from {t0},graph 0 to {max(t1, t0 + 0.01)},graph 1 fc rgb '{colour}' fs solid "
                         "behind noborder")
            else:
                g.append(f"set arrow from {t0},graph 0 to {t0},graph 1 nohead lc rgb "
                         f"'{'black' if kind == 'kill' else 'magenta'}'")
        i = 2
        for name, keys in PANELS:
            parts = []
            for key, label, rgb in keys:
                parts.append(f"'{data}' using 1:{i} with lines lw 2 lc rgb '#{rgb[0]:02x}{rgb[1]:02x}{rgb[2]:02x}' "
                             f"title '{label.lower()}'")
                i += 1
            g.append(f"set ylabel '{name.lower()}'")
            g.append("plot " + ", ".join(parts))
        g.append("unset multiplot")
        subprocess.run(["gnuplot"], input="\n".join(g), text=True, check=True, capture_output=True)
        return "gnuplot"
    finally:
        shutil.rmtree(d, ignore_errors=True)


# ---------------------------------------------------------------- our own
FONT = {  # 3x5, rows top to bottom
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001001001001",
    "8": "111101111101111", "9": "111101111001111", "A": "010101111101101", "B": "110101110101110",
    "C": "011100100100011", "D": "110101101101110", "E": "111100110100111", "F": "111100110100100",
    "G": "011100101101011", "H": "101101111101101", "I": "111010010010111", "J": "001001001101010",
    "K": "101101110101101", "L": "100100100100111", "M": "101111111101101", "N": "110101101101101",
    "O": "010101101101010", "P": "110101110100100", "Q": "010101101110011", "R": "110101110101101",
    "S": "011100010001110", "T": "111010010010010", "U": "101101101101111", "V": "101101101101010",
    "W": "101101111111101", "X": "101101010101101", "Y": "101101010010010", "Z": "111001010100111",
    " ": "000000000000000", ".": "000000000000010", "-": "000000111000000", "/": "001001010100100",
    ":": "000010000010000", "(": "010100100100010", ")": "010001001001010", ",": "000000000010100",
    "+": "000010111010000", "%": "101001010100101", "=": "000111000111000",
}


class Canvas:
    def __init__(self, w, h):
        self.w, self.h = w, h
        self.px = bytearray(b"\xff" * (w * h * 3))

    def set(self, x, y, c):
        if 0 <= x < self.w and 0 <= y < self.h:
            i = (y * self.w + x) * 3
            self.px[i:i + 3] = bytes(c)

    def rect(self, x0, y0, x1, y1, c):
        for y in range(max(0, y0), min(self.h, y1)):
            for x in range(max(0, x0), min(self.w, x1)):
                self.set(x, y, c)

    def line(self, x0, y0, x1, y1, c, width=1):
        dx, dy = abs(x1 - x0), -abs(y1 - y0)
        sx, sy = (1 if x0 < x1 else -1), (1 if y0 < y1 else -1)
        err = dx + dy
        while True:
            for k in range(width):
                self.set(x0, y0 + k, c)
            if x0 == x1 and y0 == y1:
                break
            e2 = 2 * err
            if e2 >= dy:
                err += dy
                x0 += sx
            if e2 <= dx:
                err += dx
                y0 += sy

    def text(self, x, y, s, c=(0, 0, 0), scale=2):
        for ch in s.upper():
            g = FONT.get(ch, FONT[" "])
            for r in range(5):
                for col in range(3):
                    if g[r * 3 + col] == "1":
                        self.rect(x + col * scale, y + r * scale, x + (col + 1) * scale, y + (r + 1) * scale, c)
            x += 4 * scale

    def png(self, path):
        raw = b"".join(b"\x00" + bytes(self.px[y * self.w * 3:(y + 1) * self.w * 3]) for y in range(self.h))

        def chunk(tag, data):
            return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xffffffff)
        with open(path, "wb") as f:
            f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", self.w, self.h, 8, 2, 0, 0, 0))
                    + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def fmt(v):
    return f"{v:.0f}" if abs(v) >= 10 else f"{v:.1f}"


def plot_own(rows, faults, path, title):
    W, H = 1000, 860
    left, right, top = 70, 20, 40
    ph, gap = 170, 30
    cv = Canvas(W, H)
    cv.text(left, 12, title)
    all_x = [float(r["t_s"]) / 60.0 for r in rows if r.get("t_s") not in (None, "")]
    x_max = max(all_x) if all_x else 1.0
    x_max = max(x_max, 1e-3)

    def X(x):
        return left + int((x / x_max) * (W - left - right - 1))
    for n, (name, keys) in enumerate(PANELS):
        y0 = top + n * (ph + gap)
        y1 = y0 + ph
        ss = [series(rows, k) for k, _, _ in keys]
        vals = [v for _, ys, _ in ss for v in ys]
        lo, hi = (min(vals), max(vals)) if vals else (0.0, 1.0)
        if hi - lo < 1e-9:
            lo, hi = lo - 1, hi + 1
        pad = 0.05 * (hi - lo)
        lo, hi = lo - pad, hi + pad
        if n < 2:
            lo = 0.0   # memory and descriptors from zero

        def Y(v):
            return y1 - int((v - lo) / (hi - lo) * (ph - 1))
        for kind, t0, t1 in spans(faults):
            if kind.startswith("flap"):
                cv.rect(X(t0), y0, max(X(t1), X(t0) + 2), y1, (255, 200, 200) if kind == "flap-close" else (255, 225, 160))
        for kind, t0, t1 in spans(faults):
            if not kind.startswith("flap"):
                cv.line(X(t0), y0, X(t0), y1, (0, 0, 0) if kind == "kill" else (220, 0, 220))
        cv.line(left, y0, left, y1, (0, 0, 0))
        cv.line(left, y1, W - right, y1, (0, 0, 0))
        cv.text(4, y0, fmt(hi))
        cv.text(4, y1 - 10, fmt(lo))
        cv.text(left + 6, y0 - 14, name)
        lx = left + 6 + 4 * 2 * (len(name) + 2)
        for (key, label, rgb), (xs, ys, br) in zip(keys, ss):
            cv.rect(lx, y0 - 10, lx + 14, y0 - 6, rgb)
            cv.text(lx + 18, y0 - 14, label, rgb)
            lx += 18 + 8 * (len(label) + 2)
            for i in range(1, len(xs)):
                if br[i]:   # a console's restart, or a sample missing: not joined
                    continue
                cv.line(X(xs[i - 1]), Y(ys[i - 1]), X(xs[i]), Y(ys[i]), rgb, width=2)
        if n == len(PANELS) - 1:
            step = max(1, int(x_max / 10 + 0.999))
            m = 0
            while m <= x_max + 1e-9:
                cv.line(X(m), y1, X(m), y1 + 4, (0, 0, 0))
                cv.text(X(m) - 4, y1 + 8, str(m))
                m += step
            cv.text(W // 2 - 30, y1 + 22, "MINUTES")
    cv.png(path)
    return "built-in drawing (no matplotlib or gnuplot here)"


def plot(rows, faults, path, title="soak"):
    try:
        import matplotlib  # noqa: F401
        return plot_matplotlib(rows, faults, path, title)
    except ImportError:
        pass
    if shutil.which("gnuplot"):
        try:
            return plot_gnuplot(rows, faults, path, title)
        except (subprocess.CalledProcessError, OSError):
            pass
    return plot_own(rows, faults, path, title)


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    with open(sys.argv[1]) as f:
        rows = list(csv.DictReader(f))
    faults = []
    if len(sys.argv) == 4:
        with open(sys.argv[2]) as f:
            faults = json.load(f).get("faults", [])
    print(plot(rows, faults, sys.argv[-1]))


if __name__ == "__main__":
    main()
