#!/usr/bin/env python3
"""The two-site soak: pd-remote and pd-console on loopback for a long run, with faults.

    tests/soak/soak.sh --bin build/bin --minutes 30 --out soak-out

pd-console connects to pd-remote through flap_proxy.py (a TCP proxy on loopback). Both sites
drop --loss of what they send and add --add-delay plus --jitter. Every --flap-every seconds the
proxy cuts the link for --flap-seconds (alternately closing every connection and refusing new
ones, and stalling them: the pulled cable that only the heartbeats notice). Every --kill-every
seconds (offset by half a flap period, so that the two never coincide) the console is killed
with SIGKILL and started again. Every --sample-every seconds both processes' resident memory
(/proc/PID/status) and open descriptors (/proc/PID/fd) are sampled with the programs' own
figures (pd-remote's status lines, pd-console's stderr and views). At the end: OUT/soak.csv,
OUT/soak-summary.json, one line on stdout, OUT/soak.png; exit 1 naming every reason on a
failure (see tests/soak/README.md for the rules).
"""
import argparse
import json
import math
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
MIB = 1024.0 * 1024.0
CLK_TCK = os.sysconf("SC_CLK_TCK")

# ---------------------------------------------------------------- the programs' lines
RE_REMOTE_STATUS = re.compile(
    r"pd-remote: (\d+) commands, (\d+) frames sent, (\d+) holds, link (\w+) \(sent (\d+), dropped video (\d+), "
    r"refused keys (\d+)\)(?:; model v(\d+): (\d+) points, (\d+) keyframes, (\d+) facets, (\d+) updates sent, "
    r"(\d+) map saves(?:, (\d+) MiB of keyframe images in memory)?)?(.*)$")
RE_REMOTE_LINK = re.compile(r"pd-remote: link (up|lost|connecting|handshaking|refused)(?:: (.*))?$")
RE_REMOTE_BENIGN = re.compile(r"pd-remote: (listening on |map saved to |loaded |done: )")
RE_REMOTE_FATAL = re.compile(r"internal error|the arm faulted|the arm did not start|saving the map:|"
                             r"last changes are not on disk|is incomplete|log lines not written|"
                             r"not an allowed operator|--map:|the mock rig:|renderer:")
RE_CONSOLE_LOST = re.compile(r"pd-console: link lost(?:: (.*))?$")
RE_CONSOLE_BACK = re.compile(r"pd-console: link back")
RE_CONSOLE_CONNECTED = re.compile(r"pd-console: connected to ")
RE_CONSOLE_BENIGN = re.compile(r"pd-console: (connecting to |showing |\d+ views |another console .* is in control)|^wrote ")
RE_CONSOLE_FATAL = re.compile(r"internal error|pd-console: the view|pd-console: the truth|could not write|"
                              r"refused this console|no remote answered|could not be written|"
                              r"the remote's camera sends|renderer|--out:|disk full|--video:")
RE_CONSOLE_SHOWING = re.compile(r"pd-console: showing (\w+):")
RE_FRAME = re.compile(r"frame_(\d+)\.png$")


def now():
    return time.monotonic()


# ---------------------------------------------------------------- statistics (no numpy here)
def theil_sen(xs, ys):
    """Median of the pairwise slopes: a step or a spike moves it far less than a least-squares fit."""
    n = len(xs)
    if n < 2:
        return None
    slopes = []
    step = max(1, n // 120)   # at most ~120 points: ~7k pairs
    idx = list(range(0, n, step))
    for a in range(len(idx)):
        for b in range(a + 1, len(idx)):
            i, j = idx[a], idx[b]
            if xs[j] != xs[i]:
                slopes.append((ys[j] - ys[i]) / (xs[j] - xs[i]))
    if not slopes:
        return None
    slopes.sort()
    m = len(slopes)
    return slopes[m // 2] if m % 2 else 0.5 * (slopes[m // 2 - 1] + slopes[m // 2])


def median(v):
    v = sorted(v)
    if not v:
        return None
    m = len(v)
    return v[m // 2] if m % 2 else 0.5 * (v[m // 2 - 1] + v[m // 2])


def least_squares(xs, ys):
    n = len(xs)
    if n < 3:
        return None
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return None
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


# ---------------------------------------------------------------- /proc
def proc_sample(pid, name):
    """VmRSS, RssAnon, VmHWM (MiB), threads, open fds, CPU seconds; None when the process is gone
    or not yet the program (setpriv before its exec)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            st = {}
            for line in f:
                k, _, v = line.partition(":")
                st[k] = v.strip()
        fds = len(os.listdir(f"/proc/{pid}/fd"))
        with open(f"/proc/{pid}/stat") as f:
            stat = f.read()
        fields = stat[stat.rindex(")") + 2:].split()
        cpu = (int(fields[11]) + int(fields[12])) / CLK_TCK
    except (FileNotFoundError, ProcessLookupError, ValueError, PermissionError):
        return None
    if st.get("State", "").startswith("Z") or st.get("Name") != name[:15]:
        return None

    def kb(k):
        v = st.get(k, "0 kB").split()[0]
        return int(v) / 1024.0

    return {"rss": kb("VmRSS"), "anon": kb("RssAnon"), "hwm": kb("VmHWM"), "threads": int(st.get("Threads", "0")),
            "fds": fds, "cpu": cpu}


def loadavg():
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except (OSError, ValueError):
        return None


# ---------------------------------------------------------------- children
class Child:
    """A program run by the soak: its stdout and stderr read line by line on threads, each line
    stamped with the time it arrived, logged to OUT/NAME.log and queued for the main loop."""

    def __init__(self, name, argv, log_path, events, env=None):
        self.name = name
        self.argv = argv
        prefix = ["setpriv", "--pdeathsig", "TERM"] if shutil.which("setpriv") else []   # gone with the soak
        self.log = open(log_path, "a", buffering=1)
        self.log.write(f"# {' '.join(argv)}\n")
        self.t0 = now()
        self.p = subprocess.Popen(prefix + argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, env=env, start_new_session=True)
        self.pid = self.p.pid
        self.events = events
        self.lock = threading.Lock()
        self.tail = []
        self.threads = [threading.Thread(target=self._read, args=(s, tag), daemon=True)
                        for s, tag in ((self.p.stdout, "out"), (self.p.stderr, "err"))]
        for t in self.threads:
            t.start()
        self.last_cpu = None

    def _read(self, stream, tag):
        for raw in iter(stream.readline, b""):
            line = raw.decode(errors="replace").rstrip("\n")
            t = now()
            with self.lock:
                self.log.write(f"[{t - Child.t_base:9.3f} {tag}] {line}\n")
                self.tail = (self.tail + [line])[-20:]
            self.events.put((t, self.name, line))
        stream.close()

    def alive(self):
        return self.p.poll() is None

    def send(self, sig):
        if self.alive():
            try:
                os.kill(self.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout, sig=signal.SIGINT):
        """SIGINT (the programs' clean stop), then SIGKILL after timeout; returns the exit status."""
        self.send(sig)
        try:
            self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.send(signal.SIGKILL)
            self.p.wait(timeout=30)
        self.join()
        return self.p.returncode

    def join(self):
        for t in self.threads:
            t.join(timeout=5)
        with self.lock:
            self.log.flush()


Child.t_base = now()   # the soak's time zero, set again when the run starts


# ---------------------------------------------------------------- the soak
class Soak:
    def __init__(self, a):
        self.a = a
        self.out = os.path.abspath(a.out)
        self.bin = os.path.abspath(a.bin)
        self.events = queue.Queue()
        self.T = a.minutes * 60.0
        self.t0 = now()            # set again when the run starts
        self.reasons = []          # why the soak fails
        self.notes = []            # what is worth reading, not a failure
        self.faults = []           # injected faults and what the programs did about each
        self.unplanned = []        # outages nobody injected
        self.rows = []             # the samples
        self.remote = None
        self.console = None
        self.proxy = None
        self.life = 0
        self.lives = []            # one per console process: {life, pid, start, end, ended, ...}
        self.status = {}           # pd-remote's latest status line
        self.remote_link = "connecting"
        self.console_up = False
        self.remote_losses = 0
        self.remote_ups = 0
        self.console_losses = 0
        self.console_backs = 0
        self.console_connects = 0
        self.proxy_stats = {}
        self.proxy_events = []
        self.done_line = None
        self.trace_pos = 0
        self.trace_buf = b""
        self.trace_ref = None
        self.last_move = None      # our clock: the last time the arm moved 1 mm
        self.trace_clock_ok = None
        self.planned = []          # (time, action, arg), sorted
        self.stopping = False
        self.interrupted = None
        self.spurious_anchor_warnings = 0
        self.program_faults = []   # what the programs reported (a subset of reasons)
        self.still_reported = None
        self.console_mode = None   # what pd-console shows (its `showing MODE:` lines)
        self.stop_at = None        # when the soak began to stop the programs: a link lost then is planned
        self.holds_run = None      # pd-remote's holds before the stop

    # ---------------------------------------------------------------- helpers
    def t(self, at=None):
        return (now() if at is None else at) - self.t0

    def log(self, msg, at=None):
        line = f"[{self.t(at):9.3f}] {msg}"
        self.eventlog.write(line + "\n")
        self.eventlog.flush()
        if self.a.verbose:
            print("soak: " + line, flush=True)

    def fail(self, msg):
        if msg not in self.reasons:
            self.reasons.append(msg)
            self.log("FAIL: " + msg)

    def reported(self, msg):
        """A fault the programs themselves report: a failure, and counted as theirs."""
        if msg not in self.program_faults:
            self.program_faults.append(msg)
        self.fail(msg)

    def note(self, msg):
        if msg not in self.notes:
            self.notes.append(msg)
            self.log("note: " + msg)

    # ---------------------------------------------------------------- set-up
    def prepare(self):
        a = self.a
        for prog in ("pd-remote", "pd-console", "pd-diag"):
            if not os.access(os.path.join(self.bin, prog), os.X_OK):
                sys.exit(f"soak: {self.bin}/{prog}: not found or not executable (--bin: the folder of the built programs)")
        if os.path.isdir(self.out) and os.listdir(self.out):
            if not os.path.exists(os.path.join(self.out, ".soak")):
                sys.exit(f"soak: {self.out} exists and is not a soak's output folder: give another --out")
            shutil.rmtree(self.out)
        os.makedirs(self.out, exist_ok=True)
        open(os.path.join(self.out, ".soak"), "w").close()
        self.eventlog = open(os.path.join(self.out, "events.log"), "w")
        keys = os.path.join(self.out, "keys")
        for base in ("remote", "console"):
            r = subprocess.run([os.path.join(self.bin, "pd-diag"), "keygen", os.path.join(keys, base)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"soak: pd-diag keygen: {r.stderr.strip()}")
        self.keys = keys
        # The schedule: flaps on multiples of --flap-every, kills half a flap period later than
        # multiples of --kill-every; none in the last stretch, so that each one is seen through.
        tail = a.reconnect_bound + 15
        k = 1
        mode = 0
        while k * a.flap_every + a.flap_seconds + tail <= self.T:
            t = k * a.flap_every
            m = ("close", "stall")[mode % 2] if a.flap_mode == "both" else a.flap_mode
            self.planned.append((t, "flap", m))
            self.planned.append((t + a.flap_seconds, "restore", m))
            mode += 1
            k += 1
        cuts = [(t, t + a.flap_seconds) for t, act, _ in self.planned if act == "flap"]
        k = 1
        while True:
            t = k * a.kill_every + a.flap_every / 2
            # never in a cut or in the 10 s after one, nor 10 s before the next (every fault is seen
            # through on its own)
            while any(c0 - 10 < t < c1 + 10 for c0, c1 in cuts):
                t += 1
            if t + a.restart_after + tail > self.T:
                break
            self.planned.append((t, "kill", None))
            k += 1
        self.planned.sort(key=lambda x: x[0])
        n_flaps = sum(1 for p in self.planned if p[1] == "flap")
        n_kills = sum(1 for p in self.planned if p[1] == "kill")
        if n_flaps == 0 or n_kills == 0:
            self.note(f"the schedule has {n_flaps} flaps and {n_kills} kills in {a.minutes} minutes "
                      "(lengthen --minutes or shorten --flap-every / --kill-every)")
        self.env = dict(os.environ, LP_NUM_THREADS=os.environ.get("LP_NUM_THREADS", "0"))

    def link_flags(self, seed):
        a = self.a
        return ["--add-delay", str(a.add_delay), "--jitter", str(a.jitter), "--loss", str(a.loss), "--seed", str(seed)]

    def start_remote(self):
        a = self.a
        argv = [os.path.join(self.bin, "pd-remote"), "--listen", f"tcp://127.0.0.1:{a.port + 1}",
                "--key", os.path.join(self.keys, "remote.key"), "--allow", os.path.join(self.keys, "console.pub"),
                "--map", os.path.join(self.out, "remote.map"), "--status-every", str(a.status_every),
                "--trace", os.path.join(self.out, "remote-trace.csv")] + self.link_flags(a.seed) + a.remote_arg
        self.remote = Child("remote", argv, os.path.join(self.out, "remote.log"), self.events, self.env)
        self.log(f"started pd-remote (pid {self.remote.pid})")

    def start_proxy(self):
        a = self.a
        argv = [sys.executable, os.path.join(HERE, "flap_proxy.py"), "--listen", str(a.port), "--target", str(a.port + 1)]
        prefix = ["setpriv", "--pdeathsig", "TERM"] if shutil.which("setpriv") else []
        self.proxy = subprocess.Popen(prefix + argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                      start_new_session=True)
        self.proxy_log = open(os.path.join(self.out, "proxy.log"), "w", buffering=1)

        def read():
            for line in self.proxy.stdout:
                self.proxy_log.write(line)
                try:
                    ev = json.loads(line)
                except ValueError:
                    continue
                self.events.put((ev.get("t", now()), "proxy", ev))
        self.proxy_thread = threading.Thread(target=read, daemon=True)
        self.proxy_thread.start()
        self.log(f"started flap_proxy (pid {self.proxy.pid}): 127.0.0.1:{a.port} -> 127.0.0.1:{a.port + 1}")

    def proxy_cmd(self, cmd):
        try:
            self.proxy.stdin.write(cmd + "\n")
            self.proxy.stdin.flush()
        except (BrokenPipeError, ValueError):
            self.fail(f"the proxy is gone (command {cmd!r})")

    def start_console(self):
        a = self.a
        self.life += 1
        out = os.path.join(self.out, f"console-{self.life}")
        remaining = self.T - self.t() + 300   # never ends on its own: the soak stops it
        argv = [os.path.join(self.bin, "pd-console"), "--connect", f"tcp://127.0.0.1:{a.port}",
                "--key", os.path.join(self.keys, "console.key"), "--server-key", os.path.join(self.keys, "remote.pub"),
                "--out", out, "--duration", f"{remaining:.0f}", "--connect-timeout", str(a.reconnect_bound * 3)] + \
            self.link_flags(a.seed + self.life) + a.console_arg
        self.console = Child(f"console", argv, os.path.join(self.out, f"console-{self.life}.log"), self.events, self.env)
        self.console.life = self.life
        self.console_up = False
        self.console_mode = None
        self.lives.append({"life": self.life, "pid": self.console.pid, "start": self.t(self.console.t0), "end": None,
                           "ended": None, "out": out, "views": 0, "views_t": [], "connected": None})
        self.log(f"started pd-console life {self.life} (pid {self.console.pid})")

    # ---------------------------------------------------------------- faults
    def open_fault(self, kind, at, **kw):
        f = {"id": len(self.faults) + 1, "kind": kind, "t0": self.t(at), "t1": None, "life": self.life,
             "console_lost": None, "remote_lost": None, "console_back": None, "remote_up": None,
             "commands_resumed": None, "arm_moved": None, "commands_at_up": None, "verdict": None, "problems": []}
        f.update(kw)
        self.faults.append(f)
        return f

    def current_fault(self, need_unset):
        """The newest fault not yet judged whose `need_unset` mark is still missing."""
        for f in reversed(self.faults):
            if f["verdict"] is None and f[need_unset] is None:
                return f
        return None

    def attach_proxy_close(self, f):
        for ev in reversed(self.proxy_events):
            if ev["event"] == "close" and abs(ev["t"] - f["t0"]) < 3:
                f["proxy_close"] = ev
                return

    def act(self, action, arg):
        if action == "flap":
            self.proxy_cmd(f"cut {arg}")
            f = self.open_fault(f"flap-{arg}", now())
            self.log(f"fault {f['id']}: link cut ({arg}) for {self.a.flap_seconds:g} s")
        elif action == "restore":
            self.proxy_cmd("restore")
            for f in reversed(self.faults):
                if f["kind"].startswith("flap-") and f["t1"] is None:
                    f["t1"] = self.t()
                    self.log(f"fault {f['id']}: link restored")
                    break
        elif action == "kill":
            if not self.console or not self.console.alive():
                self.fail(f"at {self.t():.0f} s: no console to kill (it died before)")
                return
            f = self.open_fault("kill", now())
            c = self.console
            c.send(signal.SIGKILL)
            try:
                c.p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.fail(f"console pid {c.pid} still there 20 s after SIGKILL")
            c.join()
            f["console_lost"] = self.t()
            life = self.lives[-1]
            life["end"], life["ended"] = self.t(), f"SIGKILL (status {c.p.returncode})"
            self.scan_frames(life, prune=False)
            self.console_up = False
            self.log(f"fault {f['id']}: console life {c.life} (pid {c.pid}) killed with SIGKILL, "
                     f"status {c.p.returncode}")
            self.planned.append((self.t() + self.a.restart_after, "restart", f["id"]))
            self.planned.sort(key=lambda x: x[0])
        elif action == "restart":
            self.start_console()
            f = self.faults[arg - 1]
            f["t1"] = self.t()

    def judge_faults(self):
        """A fault is judged once everything it should cause has been seen, or at its bounds:
        the link back within --reconnect-bound of the fault's end (the link restored, the console
        restarted), then commands and the arm moving within --resume-bound of the link up."""
        a = self.a
        t = self.t()
        marks = ("remote_lost", "console_lost", "console_back", "remote_up", "commands_resumed", "arm_moved")
        for f in self.faults:
            if f["verdict"] is not None:
                continue
            kind = f["kind"]
            t1 = f["t0"] if kind == "unplanned" else f["t1"]
            complete = all(f[k] is not None for k in marks)
            if not complete and not self.stopping:
                if t1 is None:
                    continue                      # still cut, or the console not yet restarted
                back_due = t1 + a.reconnect_bound
                if f["remote_up"] is None or f["console_back"] is None:
                    if t < back_due:
                        continue
                elif t < max(back_due, f["remote_up"] + a.resume_bound):
                    continue
            p = f["problems"]
            name = f"fault {f['id']} ({kind} at {f['t0']:.0f} s)"
            if kind.startswith("flap") and f["console_lost"] is None:
                p.append("the console never said `link lost`: the cut did not reach it")
            # An outage nobody injected that only the console saw (a short drop on its side, which
            # pd-remote's heartbeat never timed out on): already a failure as such; pd-remote had no
            # link to lose or get back.
            remote_unaware = kind == "unplanned" and f["remote_lost"] is None
            if f["remote_lost"] is None and not remote_unaware:
                p.append("pd-remote never said `link lost`")
            if f["console_back"] is None:
                p.append(f"the console did not {'connect after its restart' if kind == 'kill' else 'come back'} "
                         f"within {a.reconnect_bound:g} s")
            elif t1 is not None and f["console_back"] - t1 > a.reconnect_bound:
                p.append(f"the console came back {f['console_back'] - t1:.1f} s after the fault ended "
                         f"(bound {a.reconnect_bound:g} s)")
            if remote_unaware:
                pass   # the arm's motion while the link is up is watched on its own (arm_watch)
            elif f["remote_up"] is None:
                p.append(f"pd-remote did not see the link up again within {a.reconnect_bound:g} s")
            elif f["commands_resumed"] is None:
                p.append(f"no commands reached pd-remote within {a.resume_bound:g} s of the link coming up")
            elif f["arm_moved"] is None:
                p.append(f"the arm did not move within {a.resume_bound:g} s of the link coming up (a hold that does "
                         "not clear, an arm fault, or every command clutched: a master never homed)")
            if self.stopping and not complete and t1 is not None and t < t1 + a.reconnect_bound + a.resume_bound:
                p.append("(the soak ended before this fault's bounds)")
            f["verdict"] = "ok" if not p else "failed"
            if p:
                self.fail(f"{name}: " + "; ".join(p))
            self.log(f"{name}: {f['verdict']}: " + self.fault_line(f))

    def fault_line(self, f):
        def d(k, base="t0"):
            b = f[base] if f[base] is not None else f["t0"]
            return "-" if f[k] is None else f"{f[k] - b:+.2f}s"
        return (f"remote lost {d('remote_lost')}, console lost {d('console_lost')}, console back {d('console_back', 't1')}"
                f", remote up {d('remote_up', 't1')}, commands {d('commands_resumed', 't1')}, arm moving "
                f"{d('arm_moved', 't1')} (after the fault's start / end)")

    # ---------------------------------------------------------------- the programs' lines
    def on_event(self, at, src, item):
        t = self.t(at)
        if src == "proxy":
            ev = item
            if ev["event"] == "stats":
                self.proxy_stats = ev
            else:
                ev = dict(ev, t=self.t(ev["t"]))
                self.proxy_events.append(ev)
                if ev["event"] == "close" and ev.get("why") not in ("cut", "stalled, closed at restore", "quit"):
                    self.log("proxy: connection {conn} closed: {why} (last bytes from the remote {from_remote_age_s} s "
                             "ago, from the console {from_console_age_s} s ago; {to_console_pending} bytes waiting in "
                             "the proxy for the console, blocked {console_blocked_s} s; in the last 3 s at most "
                             "{console_unread_max_3s} bytes unread in the console's socket and {remote_unread_max_3s} "
                             "in the remote's, the proxy's own loop stalled at most {proxy_loop_gap_max_3s} s)".format(
                                 **{k: ev.get(k) for k in (
                                     "conn", "why", "from_remote_age_s", "from_console_age_s", "to_console_pending",
                                     "console_blocked_s", "console_unread_max_3s", "remote_unread_max_3s",
                                     "proxy_loop_gap_max_3s")}))
                    for f in reversed(self.unplanned):
                        if abs(f["t0"] - ev["t"]) < 3 and "proxy_close" not in f:
                            f["proxy_close"] = ev
            return
        line = item
        if src == "remote":
            m = RE_REMOTE_STATUS.search(line)
            if m:
                g = m.groups()
                st = {"commands": int(g[0]), "frames_sent": int(g[1]), "holds": int(g[2]), "link": g[3],
                      "sent": int(g[4]), "dropped_video": int(g[5]), "refused_keys": int(g[6]), "t": t}
                if g[7] is not None:
                    st.update(model_version=int(g[7]), points=int(g[8]), keyframes=int(g[9]), facets=int(g[10]),
                              model_updates=int(g[11]), map_saves=int(g[12]))
                if g[13] is not None:
                    st["keyframe_image_mib"] = int(g[13])
                if g[14] and g[14].strip():
                    self.reported(f"pd-remote at {t:.0f} s: {g[14].strip('; ')}")
                if st["refused_keys"]:
                    self.reported(f"pd-remote refused {st['refused_keys']} keys (only the soak's console connects)")
                self.status = st
                for f in self.faults:
                    if f["remote_up"] is not None and f["commands_resumed"] is None and f["commands_at_up"] is not None \
                            and st["commands"] > f["commands_at_up"] and t > f["remote_up"]:
                        f["commands_resumed"] = t
                return
            m = RE_REMOTE_LINK.search(line)
            if m:
                state = m.group(1)
                self.remote_link = state
                if state == "lost" and self.stop_at is not None and t >= self.stop_at:
                    return   # the console stopped at the end
                if state == "lost":
                    self.remote_losses += 1
                    f = self.current_fault("remote_lost")
                    if f is None:
                        f = self.open_fault("unplanned", at)
                        self.unplanned.append(f)
                        self.attach_proxy_close(f)
                        self.log(f"fault {f['id']}: an outage nobody injected: pd-remote: {line}")
                    f["remote_lost"] = t
                elif state == "up":
                    self.remote_ups += 1
                    for f in self.faults:
                        if f["remote_lost"] is not None and f["remote_up"] is None:
                            f["remote_up"] = t
                            f["commands_at_up"] = self.status.get("commands", 0)
                elif state == "refused":
                    self.reported(f"pd-remote at {t:.0f} s: {line}")
                return
            if RE_REMOTE_FATAL.search(line):
                self.reported(f"pd-remote at {t:.0f} s: {line}")
            elif line.startswith("pd-remote: refused a second console"):
                self.note(f"pd-remote at {t:.0f} s: {line} (a restarted console waits for the old one to be known gone)")
            elif line.startswith("pd-remote: done: "):
                self.done_line = line
            elif not RE_REMOTE_BENIGN.search(line):
                self.note(f"pd-remote at {t:.0f} s said: {line}")
            return
        if src == "console":
            life = self.lives[-1] if self.lives else None
            if RE_CONSOLE_CONNECTED.search(line):
                self.console_connects += 1
                self.console_up = True
                if life and life["connected"] is None:
                    life["connected"] = t
                for f in self.faults:
                    if f["kind"] == "kill" and f["console_back"] is None and f["t1"] is not None:
                        f["console_back"] = t
                return
            m = RE_CONSOLE_LOST.search(line)
            if m and self.stop_at is not None and t >= self.stop_at:
                return
            if m:
                self.console_losses += 1
                self.console_up = False
                f = self.current_fault("console_lost")
                if f is None:
                    f = self.open_fault("unplanned", at)
                    self.unplanned.append(f)
                    self.attach_proxy_close(f)
                    self.log(f"fault {f['id']}: an outage nobody injected: {line}")
                f["console_lost"] = t
                return
            if RE_CONSOLE_BACK.search(line):
                self.console_backs += 1
                self.console_up = True
                for f in self.faults:
                    if f["console_lost"] is not None and f["console_back"] is None and f["kind"] != "kill":
                        f["console_back"] = t
                return
            m = RE_CONSOLE_SHOWING.search(line)
            if m:
                self.console_mode = m.group(1)
                return
            if RE_CONSOLE_BENIGN.search(line):
                return
            if "has not said where the arm is" in line:
                # pd-console says it once a connection, when it has been linked for 2 s and is not yet
                # anchored. Within a fault's recovery (the remote restarting its arm state) it is noted: a
                # real fault only if commands then never resume, which the fault's own check catches;
                # elsewhere it fails.
                recent = [f for f in self.faults if f["t1"] is not None and 0 <= t - f["t1"] <= self.a.reconnect_bound]
                if recent:
                    self.note(f"pd-console life {self.life} at {t:.0f} s, {t - recent[-1]['t1']:.1f} s after fault "
                              f"{recent[-1]['id']} ended: {line}")
                    self.spurious_anchor_warnings += 1
                    return
                self.reported(f"pd-console life {self.life} at {t:.0f} s: {line}")
            elif RE_CONSOLE_FATAL.search(line):
                self.reported(f"pd-console life {self.life} at {t:.0f} s: {line}")
            else:
                self.note(f"pd-console life {self.life} at {t:.0f} s said: {line}")

    def read_trace(self):
        """pd-remote's --trace, every control cycle: the arm's true camera position."""
        path = os.path.join(self.out, "remote-trace.csv")
        try:
            with open(path, "rb") as f:
                f.seek(self.trace_pos)
                chunk = f.read()
        except FileNotFoundError:
            return
        self.trace_pos += len(chunk)
        data = self.trace_buf + chunk
        lines = data.split(b"\n")
        self.trace_buf = lines.pop()
        moves = []
        for ln in lines:
            parts = ln.split(b",")
            if len(parts) < 7 or not parts[0].isdigit():
                continue
            tn = int(parts[0]) / 1e9
            if self.trace_clock_ok is None:
                # The remote's steady clock is CLOCK_MONOTONIC, as ours: check it once.
                self.trace_clock_ok = abs(tn - now()) < 30
                if not self.trace_clock_ok:
                    self.note("pd-remote's trace clock is not this machine's monotonic clock: arm motion is timed "
                              "when read")
            tt = tn if self.trace_clock_ok else now()
            p = (float(parts[4]), float(parts[5]), float(parts[6]))
            if self.trace_ref is None:
                self.trace_ref = p
                self.last_move = tt   # the watch on a still arm starts from the first cycle
                continue
            if math.dist(p, self.trace_ref) > 0.001:
                self.trace_ref = p
                self.last_move = tt
                moves.append(tt)
        if moves:
            for f in self.faults:
                if f["remote_up"] is not None and f["arm_moved"] is None:
                    up_abs = f["remote_up"] + self.t0
                    later = [m for m in moves if m > up_abs]
                    if later:
                        f["arm_moved"] = self.t(later[0])

    def scan_frames(self, life, prune=True):
        """pd-console writes every 30th view as OUT/frames/frame_NNNNN.png, NNNNN its views so far:
        the live count of its views. All but the newest three (and the first) are deleted."""
        d = os.path.join(life["out"], "frames")
        try:
            names = os.listdir(d)
        except FileNotFoundError:
            return
        idx = sorted(int(m.group(1)) for m in map(RE_FRAME.search, names) if m)
        if not idx:
            return
        if idx[-1] != life["views"]:
            life["views"] = idx[-1]
            life["views_t"].append((self.t(), idx[-1]))
        if prune:
            for i in idx[1:-3]:
                try:
                    os.remove(os.path.join(d, f"frame_{i:05d}.png"))
                except FileNotFoundError:
                    pass

    def views_rate(self, life, window=30.0):
        pts = life["views_t"]
        if len(pts) < 2:
            return None
        t_end, v_end = pts[-1]
        older = [p for p in pts if p[0] <= t_end - window] or pts[:1]
        t_a, v_a = older[-1]
        return (v_end - v_a) / (t_end - t_a) if t_end > t_a else None

    def sample(self):
        t = self.t()
        r = proc_sample(self.remote.pid, "pd-remote") if self.remote and self.remote.alive() else None
        c = proc_sample(self.console.pid, "pd-console") if self.console and self.console.alive() else None
        life = self.lives[-1] if self.lives else None
        if life:
            self.scan_frames(life)
        self.proxy_cmd("stats")
        row = {"t_s": round(t, 2)}
        for tag, s, ch in (("remote", r, self.remote), ("console", c, self.console)):
            if s:
                cpu = None
                if ch.last_cpu:
                    dt = t - ch.last_cpu[0]
                    cpu = 100.0 * (s["cpu"] - ch.last_cpu[1]) / dt if dt > 0 else None
                ch.last_cpu = (t, s["cpu"])
                row.update({f"{tag}_rss_mib": round(s["rss"], 2), f"{tag}_anon_mib": round(s["anon"], 2),
                            f"{tag}_hwm_mib": round(s["hwm"], 2), f"{tag}_fds": s["fds"],
                            f"{tag}_threads": s["threads"], f"{tag}_cpu_pct": None if cpu is None else round(cpu, 1)})
        st = self.status
        row.update({
            "console_life": self.life, "console_pid": self.console.pid if self.console else None,
            "console_views": life["views"] if life else None,
            "console_views_per_s": None if not life or self.views_rate(life) is None else round(self.views_rate(life), 2),
            "console_link": "up" if self.console_up else "down", "remote_link": self.remote_link,
            "remote_commands": st.get("commands"), "remote_holds": st.get("holds"),
            "remote_frames_sent": st.get("frames_sent"), "model_version": st.get("model_version"),
            "keyframes": st.get("keyframes"), "points": st.get("points"), "facets": st.get("facets"),
            "map_saves": st.get("map_saves"), "proxy_state": self.proxy_stats.get("state"),
            "proxy_conns": self.proxy_stats.get("conns"), "proxy_bytes_down": self.proxy_stats.get("bytes_down"),
            "proxy_bytes_up": self.proxy_stats.get("bytes_up"),
            "proxy_console_blocked_max_s": self.proxy_stats.get("console_blocked_max_s"),
            "proxy_to_console_pending_max": self.proxy_stats.get("to_console_pending_max"),
            "console_unread_max": self.proxy_stats.get("console_unread_max"),
            "remote_unread_max": self.proxy_stats.get("remote_unread_max"),
            "proxy_loop_gap_max_s": self.proxy_stats.get("loop_gap_max_s"),
            "arm_still_s": None if self.last_move is None else round(max(0.0, now() - self.last_move), 2),
            "console_mode": self.console_mode, "loadavg_1m": loadavg(),
        })
        self.rows.append(row)
        self.csv_row(row)

    COLUMNS = ["t_s", "remote_rss_mib", "remote_anon_mib", "remote_hwm_mib", "remote_fds", "remote_threads",
               "remote_cpu_pct", "console_life", "console_pid", "console_rss_mib", "console_anon_mib", "console_hwm_mib",
               "console_fds", "console_threads", "console_cpu_pct", "console_views", "console_views_per_s",
               "console_link", "remote_link", "remote_commands", "remote_holds", "remote_frames_sent", "model_version",
               "keyframes", "points", "facets", "map_saves", "proxy_state", "proxy_conns", "proxy_bytes_down",
               "proxy_bytes_up", "proxy_console_blocked_max_s", "proxy_to_console_pending_max", "console_unread_max",
               "remote_unread_max", "proxy_loop_gap_max_s", "arm_still_s",
               "console_mode", "loadavg_1m"]

    def csv_row(self, row):
        if not hasattr(self, "csv"):
            self.csv = open(os.path.join(self.out, "soak.csv"), "w", buffering=1)
            self.csv.write(",".join(self.COLUMNS) + "\n")
        self.csv.write(",".join("" if row.get(k) is None else str(row[k]) for k in self.COLUMNS) + "\n")

    def check_alive(self):
        if self.remote and not self.remote.alive() and not self.stopping:
            self.remote.join()
            self.fail(f"pd-remote died at {self.t():.0f} s with status {self.remote.p.returncode}: "
                      + " | ".join(self.remote.tail[-4:]))
            return False
        if self.console and not self.console.alive() and not self.stopping:
            self.console.join()
            life = self.lives[-1]
            if life["end"] is None:
                life["end"], life["ended"] = self.t(), f"died (status {self.console.p.returncode})"
                self.fail(f"pd-console life {self.life} (pid {self.console.pid}) died at {self.t():.0f} s with status "
                          f"{self.console.p.returncode}: " + " | ".join(self.console.tail[-4:]))
                self.scan_frames(life, prune=False)
                if not self.a.keep_going:
                    return False
                self.start_console()
        return True

    def arm_watch(self):
        """While the link is up and no fault is being recovered from, the arm follows the standard
        motion (never still for long): a still arm then is a hold that did not clear or a fault."""
        if self.last_move is None or self.remote_link != "up" or not self.console_up:
            return
        if any(f["verdict"] is None for f in self.faults):
            return
        still = now() - self.last_move
        last_event = max([f["t1"] or f["t0"] for f in self.faults] + [0.0])
        if still > self.a.still_bound and self.t() - last_event > self.a.still_bound and \
                self.still_reported != self.last_move:
            self.still_reported = self.last_move   # once for each time it stops
            self.fail(f"the arm has not moved for {still:.0f} s at {self.t():.0f} s with the link up "
                      "(a hold that does not clear, an arm fault, or every command clutched: a master never homed)")

    # ---------------------------------------------------------------- the run
    def run(self):
        a = self.a
        self.prepare()
        self.t0 = Child.t_base = now()
        self.log(f"soak: {a.minutes:g} min, flap every {a.flap_every:g} s for {a.flap_seconds:g} s ({a.flap_mode}), "
                 f"console kill every {a.kill_every:g} s, loss {a.loss}, jitter {a.jitter}, delay {a.add_delay}; "
                 f"binaries {self.bin}")
        self.log("schedule: " + ", ".join(f"{act} {arg or ''}@{t:.0f}s".replace(" @", "@") for t, act, arg in self.planned))
        self.start_proxy()
        self.start_remote()
        # pd-remote says it listens before any console may connect
        deadline = now() + 60
        while now() < deadline and self.remote.alive():
            try:
                at, src, item = self.events.get(timeout=0.5)
            except queue.Empty:
                continue
            self.on_event(at, src, item)
            if src == "remote" and "listening on" in item:
                break
        if not self.remote.alive():
            self.fail(f"pd-remote did not start: " + " | ".join(self.remote.tail[-4:]))
            return self.finish()
        self.start_console()
        next_sample = now()
        end = self.t0 + self.T
        try:
            while now() < end and self.interrupted is None:
                while True:
                    try:
                        at, src, item = self.events.get_nowait()
                    except queue.Empty:
                        break
                    self.on_event(at, src, item)
                self.read_trace()
                while self.planned and self.planned[0][0] <= self.t():
                    _, action, arg = self.planned.pop(0)
                    self.act(action, arg)
                if now() >= next_sample:
                    self.sample()
                    next_sample += a.sample_every
                self.judge_faults()
                self.arm_watch()
                if not self.check_alive():
                    break
                if self.lives and self.lives[-1]["connected"] is None and \
                        self.t() - self.lives[-1]["start"] > a.reconnect_bound * 3 + 5:
                    self.fail(f"pd-console life {self.life} has not connected {self.t() - self.lives[-1]['start']:.0f} s "
                              "after it started")
                    break
                time.sleep(0.2)
        except KeyboardInterrupt:
            self.interrupted = "SIGINT"
        return self.finish()

    def finish(self):
        a = self.a
        self.stopping = True
        if self.interrupted:
            self.fail(f"the soak was interrupted ({self.interrupted}) at {self.t():.0f} s of {self.T:.0f}")
        if self.remote and self.remote.alive():
            self.sample()
        # what came before the stop is judged as the run's
        while True:
            try:
                at, src, item = self.events.get_nowait()
            except queue.Empty:
                break
            self.on_event(at, src, item)
        self.holds_run = self.status.get("holds")
        self.stop_at = self.t()
        # The console first (SIGINT: it writes metrics.json), then the remote (its done line).
        console_rc = None
        if self.console and self.console.alive():
            life = self.lives[-1]
            self.scan_frames(life, prune=False)
            console_rc = self.console.stop(timeout=120)
            life["end"], life["ended"] = self.t(), f"SIGINT at the end (status {console_rc})"
            if console_rc != 0:
                self.fail(f"pd-console life {self.life} exited with status {console_rc} when stopped: "
                          + " | ".join(self.console.tail[-4:]))
        remote_rc = None
        if self.remote:
            if self.remote.alive():
                remote_rc = self.remote.stop(timeout=180)
                if remote_rc != 0:
                    self.fail(f"pd-remote exited with status {remote_rc} when stopped: "
                              + " | ".join(self.remote.tail[-4:]))
            else:
                remote_rc = self.remote.p.returncode
        if self.proxy:
            self.proxy_cmd("quit")
            try:
                self.proxy.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proxy.kill()
                self.proxy.wait()
            self.proxy_thread.join(timeout=5)
        while True:
            try:
                at, src, item = self.events.get_nowait()
            except queue.Empty:
                break
            self.on_event(at, src, item)
        self.read_trace()
        self.judge_faults()
        summary = self.summarise(console_rc, remote_rc)
        with open(os.path.join(self.out, "soak-summary.json"), "w") as f:
            json.dump(summary, f, indent=2)
        line = self.one_line(summary)
        with open(os.path.join(self.out, "soak-summary.txt"), "w") as f:
            f.write(line + "\n")
            for r in self.reasons:
                f.write("FAIL: " + r + "\n")
            for n in self.notes:
                f.write("note: " + n + "\n")
        if not a.no_plot:
            try:
                sys.path.insert(0, HERE)
                sys.dont_write_bytecode = True   # no __pycache__ in the source tree
                import soak_plot
                how = soak_plot.plot(self.rows, self.faults, os.path.join(self.out, "soak.png"),
                                     f"soak {self.T / 60:g} min")
                self.log(f"plot: {os.path.join(self.out, 'soak.png')} ({how})")
            except Exception as e:   # the plot is optional; the verdict is not
                self.log(f"plot: not drawn: {e}")
        self.log(line)
        print(line)
        for r in self.reasons:
            print("soak: FAIL: " + r)
        if self.notes and a.verbose:
            for n in self.notes:
                print("soak: note: " + n)
        return 1 if self.reasons else 0

    # ---------------------------------------------------------------- the verdict
    def excess(self, tag, pts):
        """Theil-Sen slope of VmRSS (MiB/h) over these samples, less what the keyframes added in
        them explain: (slope, keyframes/h, explained, excess, hours)."""
        a = self.a
        hrs = [r["t_s"] / 3600.0 for r in pts]
        slope = theil_sen(hrs, [r[f"{tag}_rss_mib"] for r in pts]) or 0.0
        kf = [(r["t_s"] / 3600.0, r["keyframes"]) for r in pts if r.get("keyframes") is not None]
        kf_slope = max(0.0, (theil_sen([p[0] for p in kf], [p[1] for p in kf]) or 0.0) if len(kf) >= 2 else 0.0)
        explained = (a.kf_allowance_remote if tag == "remote" else a.kf_allowance_console) * kf_slope
        return slope, kf_slope, explained, slope - explained, hrs[-1] - hrs[0]

    def growth(self, tag, rows, t_start, t_end, life_label):
        """The rule for memory that does not level off (tests/soak/README.md): over the last half of
        the life, and over each half of that, the growth beyond what the keyframes explain."""
        a = self.a
        w0 = max(t_start + a.warmup, (t_start + t_end) / 2)
        pts = [r for r in rows if r["t_s"] >= w0 and r.get(f"{tag}_rss_mib") is not None]
        res = {"window_s": [round(w0, 1), round(t_end, 1)], "samples": len(pts)}
        if len(pts) < 8 or t_end - w0 < a.min_window:
            res["verdict"] = "too short to judge"
            return res
        slope, kf_slope, explained, excess, hours = self.excess(tag, pts)
        wm = pts[0]["t_s"] + (pts[-1]["t_s"] - pts[0]["t_s"]) / 2
        halves = [self.excess(tag, [r for r in pts if r["t_s"] <= wm]), self.excess(tag, [r for r in pts if r["t_s"] >= wm])]
        rss = [r[f"{tag}_rss_mib"] for r in pts]
        kfs = [r["keyframes"] for r in pts if r.get("keyframes") is not None]
        res.update({"rss_slope_mib_per_h": round(slope, 2), "keyframes_per_h": round(kf_slope, 2),
                    "explained_mib_per_h": round(explained, 2), "excess_mib_per_h": round(excess, 2),
                    "excess_mib_over_window": round(excess * hours, 2),
                    "excess_mib_per_h_halves": [round(h[3], 2) for h in halves],
                    "rss_window_start_mib": round(median(rss[:max(1, len(rss) // 8)]), 1),
                    "rss_window_end_mib": round(median(rss[-max(1, len(rss) // 8):]), 1),
                    "keyframes_window": [kfs[0], kfs[-1]] if kfs else None})
        grows = excess > a.rss_slope and excess * hours > a.rss_floor and all(h[3] > a.rss_slope / 2 for h in halves)
        res["verdict"] = "grows" if grows else "levels off"
        if grows:
            self.fail(f"{life_label}: resident memory grows {excess:.1f} MiB/h beyond the model's growth over "
                      f"{w0:.0f}-{t_end:.0f} s, and in both halves of that ({halves[0][3]:.1f}, {halves[1][3]:.1f}); "
                      f"{slope:.1f} MiB/h fitted, {kf_slope:.0f} keyframes/h explain {explained:.1f}; limits "
                      f"{a.rss_slope:g} MiB/h and {a.rss_floor:g} MiB")
        elif kfs and kfs[-1] - kfs[0] > max(5, 0.1 * kfs[0]):
            self.note(f"{life_label}: the map grew from {kfs[0]} to {kfs[-1]} keyframes in the last half "
                      f"({w0:.0f}-{t_end:.0f} s): the memory rule allowed "
                      f"{explained:.0f} MiB/h for it, and is as much weaker")
        return res

    def fd_growth(self, tag, rows, t_start, t_end, life_label):
        """Descriptors do not grow at all once a process runs: the median of the last quarter of
        its life against the median of the first quarter after the warm-up (medians: a connection
        being replaced at the moment of a sample is not a leak)."""
        a = self.a
        fds = [r[f"{tag}_fds"] for r in rows if r["t_s"] >= t_start + a.warmup and r.get(f"{tag}_fds") is not None]
        if len(fds) < 4:
            return {"fd_verdict": "too short to judge"}
        q = max(1, len(fds) // 4)
        fd_a, fd_b = median(fds[:q]), median(fds[-q:])
        res = {"fds_after_warmup": fd_a, "fds_last_quarter": fd_b, "fds_max": max(fds)}
        if fd_b - fd_a > a.fd_slack:
            self.fail(f"{life_label}: open descriptors grow from {fd_a:g} to {fd_b:g} over {t_start + a.warmup:.0f}-"
                      f"{t_end:.0f} s (slack {a.fd_slack})")
            res["fd_verdict"] = "grows"
        else:
            res["fd_verdict"] = "steady"
        return res

    def summarise(self, console_rc, remote_rc):
        a = self.a
        rows = self.rows
        t_end = rows[-1]["t_s"] if rows else 0.0

        def first(tag, key, rs):
            for r in rs:
                if r.get(f"{tag}_{key}") is not None:
                    return r[f"{tag}_{key}"]
            return None

        def last(tag, key, rs):
            return first(tag, key, list(reversed(rs)))

        # "start": the first sample 10 s after the console first connected (both programs running
        # and linked); "warm": the first after --warmup; "end": the last before the stop
        c0 = (self.lives[0]["connected"] or 0.0) if self.lives else 0.0
        after = lambda rs, t: [r for r in rs if r["t_s"] >= t]
        remote = {"pid": self.remote.pid if self.remote else None, "exit_status": remote_rc,
                  "rss_start_mib": first("remote", "rss_mib", after(rows, c0 + 10)),
                  "rss_warm_mib": first("remote", "rss_mib", after(rows, a.warmup)),
                  "rss_end_mib": last("remote", "rss_mib", rows),
                  "rss_max_mib": max([r["remote_rss_mib"] for r in rows if r.get("remote_rss_mib")] or [None]) if rows else None,
                  "fds_start": first("remote", "fds", after(rows, c0 + 10)), "fds_end": last("remote", "fds", rows),
                  "threads_end": last("remote", "threads", rows)}
        remote["growth"] = self.growth("remote", rows, 0.0, t_end, "pd-remote")
        remote["growth"].update(self.fd_growth("remote", rows, 0.0, t_end, "pd-remote"))
        # the model's cost per keyframe over the whole run (for reading; the rule uses --kf-allowance)
        kr = [(r["keyframes"], r["remote_rss_mib"]) for r in rows if r.get("keyframes") and r.get("remote_rss_mib")]
        remote["rss_per_keyframe_mib_fit"] = None if len(kr) < 3 or least_squares(*zip(*kr)) is None \
            else round(least_squares(*zip(*kr)), 3)
        lives = []
        for life in self.lives:
            rs = [r for r in rows if r.get("console_life") == life["life"]]
            L = {k: life[k] for k in ("life", "pid", "start", "end", "ended", "connected", "views")}
            c1 = (life["connected"] or life["start"]) + 10
            L["rss_start_mib"], L["rss_end_mib"] = first("console", "rss_mib", after(rs, c1)), last("console", "rss_mib", rs)
            L["rss_warm_mib"] = first("console", "rss_mib", after(rs, life["start"] + a.warmup))
            L["rss_max_mib"] = max([r["console_rss_mib"] for r in rs if r.get("console_rss_mib")] or [None])
            L["fds_start"], L["fds_end"] = first("console", "fds", after(rs, c1)), last("console", "fds", rs)
            span = (life["views_t"][-1][0] - life["views_t"][0][0]) if len(life["views_t"]) > 1 else 0
            L["views_per_s"] = round((life["views_t"][-1][1] - life["views_t"][0][1]) / span, 2) if span > 0 else None
            L["growth"] = self.growth("console", rs, life["start"], life["end"] or t_end,
                                      f"pd-console life {life['life']}")
            L["growth"].update(self.fd_growth("console", rs, life["start"], life["end"] or t_end,
                                              f"pd-console life {life['life']}"))
            mpath = os.path.join(life["out"], "metrics.json")
            if os.path.exists(mpath):
                try:
                    with open(mpath) as f:
                        m = json.load(f)
                    L["metrics"] = {"frames": m.get("frames"), "link": m.get("link"), "model": m.get("model"),
                                    "counters": m.get("counters"), "mode_share": m.get("mode_share")}
                    if life["connected"] is not None and life["end"] is not None and m.get("frames") is not None:
                        L["views_per_s"] = round(m["frames"] / max(1e-6, life["end"] - life["connected"]), 2)
                        L["views"] = m["frames"]
                except (ValueError, OSError) as e:
                    self.fail(f"pd-console life {life['life']}: metrics.json does not read: {e}")
            lives.append(L)
        last_metrics = lives[-1].get("metrics") if lives else None
        if lives and "SIGINT" in (lives[-1]["ended"] or "") and last_metrics is None:
            self.fail("the last pd-console wrote no metrics.json when stopped")
        if last_metrics:
            c = last_metrics.get("counters") or {}
            lk = last_metrics.get("link") or {}
            for k, what in (("operator.frames_rejected", "frames the console rejected"),
                            ("console.unwritten_log_lines", "console log lines not written")):
                if c.get(k):
                    self.reported(f"pd-console: {c[k]:g} {what}")
            if lk.get("malformed"):
                self.reported(f"pd-console: {lk['malformed']} malformed messages from the remote")
        # pd-remote's done line: its faults over the whole run
        done = {}
        if self.done_line:
            for key, pat in (("commands", r"done: (\d+) commands"), ("stale", r"(\d+) stale"),
                             ("rejected", r"(\d+) rejected"), ("frames_sent", r"(\d+) frames sent"),
                             ("holds", r"(\d+) holds for a lost console"), ("late_cycles", r"(\d+) late control"),
                             ("ik_failures", r"(\d+) poses out of"), ("arm_errors", r"(\d+) arm errors"),
                             ("can_dropped", r"(\d+) CAN frames"), ("malformed", r"(\d+) malformed"),
                             ("duplicates", r"(\d+) duplicates"), ("refused_keys", r"(\d+) refused keys")):
                m = re.search(pat, self.done_line)
                if m:
                    done[key] = int(m.group(1))
            m = re.search(r"\(last error: (.*?)\); link:", self.done_line)
            done["last_error"] = m.group(1) if m else None
            for k in ("rejected", "arm_errors", "malformed", "refused_keys", "can_dropped"):
                if done.get(k):
                    self.reported(f"pd-remote: {done[k]} {k.replace('_', ' ')} (done line)")
            if done.get("last_error"):
                self.reported(f"pd-remote's last error: {done['last_error']}")
        elif self.remote:
            self.fail("pd-remote wrote no done line")
        remote["done"] = done
        planned = [f for f in self.faults if f["kind"] != "unplanned"]
        # pd-remote holds the arm once before the first console and once for every loss of it
        holds = self.holds_run if self.holds_run is not None else done.get("holds")
        holds_expected = 1 + len(planned) + sum(1 for f in self.unplanned if f["remote_lost"] is not None)
        if holds is not None and holds < 1 + len(planned):
            self.fail(f"pd-remote counted {holds} holds before the stop for {len(planned)} injected faults (expected "
                      f"{holds_expected}): not every fault held the arm")
        if len(self.unplanned) > a.allow_outages:
            self.fail(f"{len(self.unplanned)} outages nobody injected (allowed {a.allow_outages}): faults "
                      + ", ".join(str(f["id"]) for f in self.unplanned))
        views = [L for L in lives if L.get("views_per_s")]
        total_views = sum(L["views"] or 0 for L in lives)
        connected_s = sum(((L["end"] or t_end) - (L["connected"] or L["start"])) for L in lives)
        flaps = [f for f in self.faults if f["kind"].startswith("flap")]
        kills = [f for f in self.faults if f["kind"] == "kill"]

        def delays(fs, k, base):
            v = [f[k] - f[base] for f in fs if f[k] is not None and f[base] is not None]
            return {"n": len(v), "min_s": round(min(v), 2), "max_s": round(max(v), 2)} if v else {"n": 0}

        st = self.status
        return {
            "result": "fail" if self.reasons else "pass",
            "reasons": self.reasons,
            "notes": self.notes,
            "duration_s": round(t_end, 1),
            "parameters": {k: v for k, v in vars(a).items()},
            "remote": remote,
            "console": {"lives": lives,
                        "rss_start_mib": lives[0]["rss_start_mib"] if lives else None,
                        "rss_end_mib": lives[-1]["rss_end_mib"] if lives else None,
                        "views": total_views,
                        "views_per_s": round(total_views / connected_s, 2) if connected_s > 0 else None,
                        "link_lost_lines": self.console_losses, "link_back_lines": self.console_backs,
                        "connects": self.console_connects},
            "holds": holds, "holds_expected": holds_expected, "holds_at_exit": done.get("holds"),
            "spurious_anchor_warnings": self.spurious_anchor_warnings,
            "reconnects": {"console_link_back": self.console_backs, "console_restarts_connected":
                           sum(1 for f in kills if f["console_back"] is not None),
                           "remote_link_up": self.remote_ups, "remote_link_lost": self.remote_losses},
            "faults_injected": {"flaps": len(flaps), "flaps_close": sum(1 for f in flaps if f["kind"] == "flap-close"),
                                "flaps_stall": sum(1 for f in flaps if f["kind"] == "flap-stall"),
                                "kills": len(kills), "unplanned_outages": len(self.unplanned),
                                "failed": sum(1 for f in self.faults if f["verdict"] == "failed")},
            "recovery": {"flap_console_lost_after_cut": delays(flaps, "console_lost", "t0"),
                         "flap_remote_lost_after_cut": delays(flaps, "remote_lost", "t0"),
                         "flap_console_back_after_restore": delays(flaps, "console_back", "t1"),
                         "flap_arm_moving_after_restore": delays(flaps, "arm_moved", "t1"),
                         "kill_remote_lost_after_kill": delays(kills, "remote_lost", "t0"),
                         "kill_console_connected_after_restart": delays(kills, "console_back", "t1"),
                         "kill_arm_moving_after_restart": delays(kills, "arm_moved", "t1")},
            "faults": [{k: (round(v, 3) if isinstance(v, float) else v) for k, v in f.items()
                        if k != "commands_at_up"} for f in self.faults],
            "faults_reported": self.program_faults,
            "model": {"remote": {k: st.get(k) for k in ("model_version", "keyframes", "points", "facets", "map_saves")},
                      "console_last": (last_metrics or {}).get("model")},
            "proxy": {k: self.proxy_stats.get(k) for k in ("accepted", "closed", "upstream_refused", "bytes_up",
                                                           "bytes_down")},
        }

    def one_line(self, s):
        r, c = s["remote"], s["console"]
        fi = s["faults_injected"]
        m = s["model"]["remote"]

        def f(v, fmt="{:.0f}"):
            return "?" if v is None else fmt.format(v)
        return (f"soak {s['result'].upper()} {s['duration_s'] / 60:.1f} min: pd-remote RSS {f(r['rss_start_mib'])} -> "
                f"{f(r['rss_end_mib'])} MiB (fds {f(r['fds_start'])} -> {f(r['fds_end'])}), pd-console RSS "
                f"{f(c['rss_start_mib'])} -> {f(c['rss_end_mib'])} MiB over {len(c['lives'])} lives; "
                f"{f(c['views_per_s'], '{:.1f}')} views/s; {fi['flaps']} flaps ({fi['flaps_close']} close, "
                f"{fi['flaps_stall']} stall), {fi['kills']} kills, {fi['unplanned_outages']} unplanned outages, "
                f"{fi['failed']} not recovered; holds {f(s['holds'])}/{s['holds_expected']}, reconnects {s['reconnects']['console_link_back']}"
                f"+{s['reconnects']['console_restarts_connected']} restarts; faults reported "
                f"{len(s['faults_reported'])}; model {f(m.get('keyframes'))} keyframes, {f(m.get('points'))} points, "
                f"{f(m.get('facets'))} facets" + ("" if not s["reasons"] else f"; {len(s['reasons'])} reasons, see "
                                                   "soak-summary.txt"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="build/bin", help="folder with pd-remote, pd-console, pd-diag (default build/bin)")
    ap.add_argument("--minutes", type=float, default=30, help="length of the soak (default 30)")
    ap.add_argument("--out", default="soak-out", help="output folder (default soak-out; replaced if it is a soak's)")
    ap.add_argument("--flap-every", type=float, help="seconds between link cuts (default: minutes*60/15, at least 30)")
    ap.add_argument("--flap-seconds", type=float, default=5, help="how long each cut lasts (default 5)")
    ap.add_argument("--flap-mode", choices=("both", "close", "stall"), default="both",
                    help="close: connections closed and refused; stall: silent; both: alternate (default)")
    ap.add_argument("--kill-every", type=float, help="seconds between console kills (default: minutes*60/3, at least 90)")
    ap.add_argument("--restart-after", type=float, default=1.0, help="seconds from the kill to the restart (default 1)")
    ap.add_argument("--loss", type=float, default=0.05, help="--loss of both sites (default 0.05)")
    ap.add_argument("--jitter", type=float, default=0.02, help="--jitter of both sites, s (default 0.02)")
    ap.add_argument("--add-delay", type=float, default=0.05, help="--add-delay of both sites, s (default 0.05)")
    ap.add_argument("--seed", type=int, default=1, help="seed (the console's is seed + its life)")
    ap.add_argument("--port", type=int, default=5690, help="the proxy's port; pd-remote listens on port+1 (default 5690)")
    ap.add_argument("--sample-every", type=float, default=5, help="seconds between samples (default 5)")
    ap.add_argument("--status-every", type=float, default=2, help="pd-remote's --status-every (default 2)")
    ap.add_argument("--reconnect-bound", type=float, default=20,
                    help="seconds from a fault's end to the console back on the link (default 20)")
    ap.add_argument("--resume-bound", type=float, default=20,
                    help="seconds from the link up to commands and the arm moving again (default 20)")
    ap.add_argument("--still-bound", type=float, default=20,
                    help="seconds the arm may stay still with the link up (default 20)")
    ap.add_argument("--warmup", type=float, default=30,
                    help="seconds of each process's start left out of the fits (default 30)")
    ap.add_argument("--min-window", type=float, default=45, help="shortest window a growth is judged on, s (default 45)")
    ap.add_argument("--rss-slope", type=float, default=20, help="MiB/h of growth beyond the model's that fails (default 20)")
    ap.add_argument("--rss-floor", type=float, default=4, help="and MiB over the window that fails (default 4)")
    ap.add_argument("--kf-allowance-remote", type=float, default=4,
                    help="MiB of resident memory a keyframe may add to pd-remote (default 4; measured 2.5-2.8)")
    ap.add_argument("--kf-allowance-console", type=float, default=3,
                    help="MiB of resident memory a keyframe may add to pd-console (default 3; measured 0.8-1.6)")
    ap.add_argument("--fd-slack", type=int, default=2, help="descriptors a window may gain (default 2)")
    ap.add_argument("--allow-outages", type=int, default=0, help="outages nobody injected that do not fail (default 0)")
    ap.add_argument("--remote-arg", action="append", default=[], metavar="ARG",
                    help="one more argument for pd-remote (repeatable; e.g. --remote-arg=--size --remote-arg=320x240)")
    ap.add_argument("--console-arg", action="append", default=[], metavar="ARG",
                    help="one more argument for pd-console (repeatable; e.g. --console-arg=--at-rest)")
    ap.add_argument("--keep-going", action="store_true", help="restart a console that died and go on (still a failure)")
    ap.add_argument("--no-plot", action="store_true", help="no OUT/soak.png")
    ap.add_argument("-v", "--verbose", action="store_true", help="print the events as they happen")
    a = ap.parse_args()
    T = a.minutes * 60
    if a.flap_every is None:
        a.flap_every = max(30.0, T / 15)
    if a.kill_every is None:
        a.kill_every = max(90.0, T / 3)
    if a.flap_seconds >= a.flap_every / 2:
        sys.exit("soak: --flap-seconds must be under half of --flap-every")
    soak = Soak(a)

    def on_term(sig, _):
        soak.interrupted = signal.Signals(sig).name
    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGHUP, on_term)
    try:
        rc = soak.run()
    finally:
        # never leave a program of ours running
        for ch in (soak.console, soak.remote):
            if ch is not None and ch.alive():
                ch.stop(timeout=30)
        if soak.proxy is not None and soak.proxy.poll() is None:
            soak.proxy.kill()
            soak.proxy.wait()
    sys.exit(rc)


if __name__ == "__main__":
    main()
