#!/usr/bin/env python3
"""A TCP proxy that can cut the link: the soak puts it between pd-console and pd-remote.

    flap_proxy.py --listen 5690 --target 5691

Forwards every connection made to 127.0.0.1:LISTEN to 127.0.0.1:TARGET, byte for byte (the
CURVE handshake and the ZMTP traffic pass through untouched). Commands, one a line, on stdin:

    cut close   close every connection (both ends see a FIN) and the listening socket: new
                connections are refused until `restore`
    cut stall   the pulled cable: stop moving bytes on every connection (nothing is read or
                written; the peers see silence and only the ZMTP heartbeats notice) and refuse
                new connections; `restore` then closes the stalled connections
    restore     listen again
    stats       print a stats line
    quit        close everything and exit

Every event is printed on stdout as one JSON object a line, with `t` = time.monotonic() (the
same CLOCK_MONOTONIC as the programs' steady clocks and the soak's).
"""
import argparse
import errno
import json
import selectors
import socket
import sys
import time

BUF_LIMIT = 4 << 20   # per direction: stop reading a side whose peer does not take its bytes


def emit(event, **kw):
    kw = {"t": round(time.monotonic(), 4), "event": event, **kw}
    sys.stdout.write(json.dumps(kw) + "\n")
    sys.stdout.flush()


def tcp_queues():
    """{(local port, remote port): (tx_queue, rx_queue)} of the loopback TCP sockets: the rx_queue
    of a program's socket is what the kernel holds for it that it has not read yet."""
    out = {}
    try:
        with open("/proc/net/tcp") as f:
            next(f)
            for line in f:
                parts = line.split()
                lp = int(parts[1].split(":")[1], 16)
                rp = int(parts[2].split(":")[1], 16)
                tx, rx = (int(x, 16) for x in parts[4].split(":"))
                out[(lp, rp)] = (tx, rx)
    except (OSError, ValueError, IndexError, StopIteration):
        pass
    return out


class Recent:
    """The largest value seen in the last `span` seconds."""

    def __init__(self, span=3.0):
        self.span, self.items = span, []

    def add(self, t, v):
        self.items.append((t, v))
        while self.items and self.items[0][0] < t - self.span:
            self.items.pop(0)

    def max(self):
        return max((v for _, v in self.items), default=0)


class Pair:
    """One forwarded connection: the client (console side) and the upstream (remote side)."""

    next_id = 1

    def __init__(self, client, upstream):
        self.id = Pair.next_id
        Pair.next_id += 1
        self.sock = {"c": client, "u": upstream}
        self.out = {"c": bytearray(), "u": bytearray()}   # bytes waiting to be written to that side
        self.stalled = False
        self.closed = False
        t = time.monotonic()
        self.last_in = {"c": t, "u": t}      # the last bytes read from that side
        self.last_out = {"c": t, "u": t}     # the last bytes written to that side
        self.blocked_since = {"c": None, "u": None}   # bytes waiting for that side since (it does not read)
        self.max_blocked = {"c": 0.0, "u": 0.0}
        self.max_pending = {"c": 0, "u": 0}
        # the programs' own unread bytes (their sockets' rx_queue), polled: the console's socket is
        # (its port, our listen port), the remote's (its listen port, our upstream port)
        self.console_port = client.getpeername()[1]
        self.upstream_port = upstream.getsockname()[1]
        self.console_rxq = Recent()
        self.remote_rxq = Recent()
        self.console_rxq_max = self.remote_rxq_max = 0   # since the last stats


class Proxy:
    def __init__(self, listen_port, target_port, host="127.0.0.1"):
        self.host, self.listen_port, self.target_port = host, listen_port, target_port
        self.sel = selectors.DefaultSelector()
        self.listener = None
        self.pairs = {}
        self.state = "open"
        self.bytes = {"up": 0, "down": 0}   # up: console -> remote; down: remote -> console
        self.accepted = self.closed_pairs = self.refused_upstream = 0
        self.running = True
        self.loop_gaps = Recent()   # how long our own loop went between two turns (are we starved?)
        self.loop_gap_max = 0.0     # since the last stats
        self.next_poll = 0.0

    # ---- listening ----
    def open_listener(self):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        for _ in range(50):   # the port may still be held for a moment after a close
            try:
                s.bind((self.host, self.listen_port))
                break
            except OSError as e:
                if e.errno != errno.EADDRINUSE:
                    raise
                time.sleep(0.1)
        else:
            s.bind((self.host, self.listen_port))
        s.listen(16)
        s.setblocking(False)
        self.sel.register(s, selectors.EVENT_READ, ("listen", None, None))
        self.listener = s

    def close_listener(self):
        if self.listener is not None:
            self.sel.unregister(self.listener)
            self.listener.close()
            self.listener = None

    def accept(self):
        try:
            c, _ = self.listener.accept()
        except (BlockingIOError, InterruptedError):
            return
        u = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            u.settimeout(2.0)
            u.connect((self.host, self.target_port))
        except OSError as e:
            self.refused_upstream += 1
            emit("upstream_refused", error=str(e))
            u.close()
            c.close()
            return
        for s in (c, u):
            s.setblocking(False)
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        p = Pair(c, u)
        self.pairs[p.id] = p
        self.accepted += 1
        self.update(p)
        emit("accept", conn=p.id, conns=len(self.pairs))

    # ---- forwarding ----
    def update(self, p):
        """(Re)register both sockets of a pair for what they can do now."""
        for side, other in (("c", "u"), ("u", "c")):
            s = p.sock[side]
            ev = 0
            if not p.stalled:
                if len(p.out[other]) < BUF_LIMIT:
                    ev |= selectors.EVENT_READ
                if p.out[side]:
                    ev |= selectors.EVENT_WRITE
            try:
                key = self.sel.get_key(s)
            except KeyError:
                key = None
            if ev == 0:
                if key is not None:
                    self.sel.unregister(s)
            elif key is None:
                self.sel.register(s, ev, ("pair", p, side))
            elif key.events != ev:
                self.sel.modify(s, ev, ("pair", p, side))

    def close_pair(self, p, why):
        if p.closed:
            return
        p.closed = True
        for s in p.sock.values():
            try:
                self.sel.unregister(s)
            except (KeyError, ValueError):
                pass
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()
        del self.pairs[p.id]
        self.closed_pairs += 1
        # What the link looked like at the close: which side had stopped reading or sending.
        t = time.monotonic()
        emit("close", conn=p.id, why=why, conns=len(self.pairs),
             from_remote_age_s=round(t - p.last_in["u"], 3), from_console_age_s=round(t - p.last_in["c"], 3),
             to_console_pending=len(p.out["c"]), to_remote_pending=len(p.out["u"]),
             console_blocked_s=round(t - p.blocked_since["c"], 3) if p.blocked_since["c"] else 0.0,
             remote_blocked_s=round(t - p.blocked_since["u"], 3) if p.blocked_since["u"] else 0.0,
             max_console_blocked_s=round(p.max_blocked["c"], 3), max_to_console_pending=p.max_pending["c"],
             console_unread_max_3s=p.console_rxq.max(), remote_unread_max_3s=p.remote_rxq.max(),
             proxy_loop_gap_max_3s=round(self.loop_gaps.max(), 3))

    def on_pair(self, p, side, mask):
        other = "u" if side == "c" else "c"
        s = p.sock[side]
        if mask & selectors.EVENT_READ:
            try:
                data = s.recv(1 << 16)
            except (BlockingIOError, InterruptedError):
                data = None
            except OSError as e:
                self.close_pair(p, f"{'console' if side == 'c' else 'remote'} side: {e}")
                return
            if data == b"":
                self.close_pair(p, f"{'console' if side == 'c' else 'remote'} side closed")
                return
            if data:
                p.last_in[side] = time.monotonic()
                p.out[other] += data
                p.max_pending[other] = max(p.max_pending[other], len(p.out[other]))
                self.bytes["up" if side == "c" else "down"] += len(data)
                self.flush(p, other)
                if p.closed:
                    return
        if mask & selectors.EVENT_WRITE:
            self.flush(p, side)
            if p.closed:
                return
        self.update(p)

    def flush(self, p, side):
        buf = p.out[side]
        while buf:
            try:
                n = p.sock[side].send(buf)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as e:
                self.close_pair(p, f"writing to the {'console' if side == 'c' else 'remote'} side: {e}")
                return
            del buf[:n]
            p.last_out[side] = time.monotonic()
        t = time.monotonic()
        if buf:
            if p.blocked_since[side] is None:
                p.blocked_since[side] = t
            p.max_blocked[side] = max(p.max_blocked[side], t - p.blocked_since[side])
        else:
            if p.blocked_since[side] is not None:
                p.max_blocked[side] = max(p.max_blocked[side], t - p.blocked_since[side])
            p.blocked_since[side] = None
        self.update(p)

    # ---- commands ----
    def command(self, line):
        words = line.split()
        if not words:
            return
        if words == ["cut", "close"]:
            self.close_listener()
            for p in list(self.pairs.values()):
                self.close_pair(p, "cut")
            self.state = "cut-close"
            emit("cut", mode="close", conns=len(self.pairs))
        elif words == ["cut", "stall"]:
            self.close_listener()
            for p in self.pairs.values():
                p.stalled = True
                self.update(p)
            self.state = "cut-stall"
            emit("cut", mode="stall", conns=len(self.pairs))
        elif words == ["restore"]:
            for p in list(self.pairs.values()):
                if p.stalled:
                    self.close_pair(p, "stalled, closed at restore")
            if self.listener is None:
                self.open_listener()
            self.state = "open"
            emit("restore", conns=len(self.pairs))
        elif words == ["stats"]:
            self.stats()
        elif words == ["quit"]:
            self.running = False
        else:
            emit("error", error=f"unknown command: {line.strip()}")

    def stats(self):
        """Counts, and for the open connections the longest the console side has left bytes
        waiting (it did not read) since the last stats, and the most bytes waiting for it."""
        t = time.monotonic()
        blocked, pending = 0.0, 0
        for p in self.pairs.values():
            b = p.max_blocked["c"]
            if p.blocked_since["c"] is not None:
                b = max(b, t - p.blocked_since["c"])
            blocked, pending = max(blocked, b), max(pending, p.max_pending["c"])
            p.max_blocked["c"], p.max_pending["c"] = 0.0, len(p.out["c"])
        c_unread = max((p.console_rxq_max for p in self.pairs.values()), default=0)
        r_unread = max((p.remote_rxq_max for p in self.pairs.values()), default=0)
        for p in self.pairs.values():
            p.console_rxq_max = p.remote_rxq_max = 0
        emit("stats", state=self.state, conns=len(self.pairs), accepted=self.accepted, closed=self.closed_pairs,
             upstream_refused=self.refused_upstream, bytes_up=self.bytes["up"], bytes_down=self.bytes["down"],
             console_blocked_max_s=round(blocked, 3), to_console_pending_max=pending,
             console_unread_max=c_unread, remote_unread_max=r_unread, loop_gap_max_s=round(self.loop_gap_max, 3))
        self.loop_gap_max = 0.0

    def run(self):
        self.open_listener()
        sys.stdin = open(sys.stdin.fileno(), "rb", buffering=0)
        self.sel.register(sys.stdin, selectors.EVENT_READ, ("stdin", None, None))
        emit("listening", port=self.listen_port, target=self.target_port)
        pending = b""
        last_turn = time.monotonic()
        while self.running:
            events = self.sel.select(timeout=0.1)
            t = time.monotonic()
            gap = t - last_turn
            last_turn = t
            self.loop_gaps.add(t, gap)
            self.loop_gap_max = max(self.loop_gap_max, gap)
            if t >= self.next_poll and self.pairs:
                self.next_poll = t + 0.1
                q = tcp_queues()
                for p in self.pairs.values():
                    c = q.get((p.console_port, self.listen_port), (0, 0))[1]
                    r = q.get((self.target_port, p.upstream_port), (0, 0))[1]
                    p.console_rxq.add(t, c)
                    p.remote_rxq.add(t, r)
                    p.console_rxq_max = max(p.console_rxq_max, c)
                    p.remote_rxq_max = max(p.remote_rxq_max, r)
            for key, mask in events:
                kind, p, side = key.data
                if kind == "listen":
                    if self.listener is not None:
                        self.accept()
                elif kind == "stdin":
                    chunk = sys.stdin.read(4096)
                    if not chunk:   # the soak is gone
                        self.running = False
                        break
                    pending += chunk
                    while b"\n" in pending:
                        line, pending = pending.split(b"\n", 1)
                        self.command(line.decode(errors="replace"))
                elif kind == "pair" and not p.closed:
                    self.on_pair(p, side, mask)
        for p in list(self.pairs.values()):
            self.close_pair(p, "quit")
        self.close_listener()
        emit("exit")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--listen", type=int, required=True, help="port to accept the console on (127.0.0.1)")
    ap.add_argument("--target", type=int, required=True, help="pd-remote's port (127.0.0.1)")
    a = ap.parse_args()
    Proxy(a.listen, a.target).run()


if __name__ == "__main__":
    main()
