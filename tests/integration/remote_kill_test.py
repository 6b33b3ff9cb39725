#!/usr/bin/env python3
"""pd-remote killed (SIGKILL) at random moments while it stores keyframes loses none it
reported stored.

    remote_kill_test.py BIN_DIR MAP_CHECK WORK_DIR [--kills N] [--seed S] [--port P]

One pd-console runs the standard motion the whole time (it reconnects to each new pd-remote);
pd-remote starts, serves it, and is killed with SIGKILL at a random moment from 0.3 to 3 s
after the console's link came up; then MAP_CHECK reads the map and the keyframe store as the
next start will, and every keyframe id the killed process had reported stored ("keyframes
stored: ...") must be in it. Every fifth run starts a new map (new keyframes come quickly
while the map is young); the others go on from the map the last kill left, so each start also
loads what a kill left behind. Exit 0 when all runs pass; 1 naming the first run that lost a
keyframe, did not load, or could not be started.
"""
import argparse
import os
import random
import re
import signal
import subprocess
import sys
import time


def wait_for(path, pattern, timeout, proc=None):
    """Waits until the file has a line matching the pattern; returns the match or None."""
    deadline = time.monotonic() + timeout
    rx = re.compile(pattern)
    while time.monotonic() < deadline:
        try:
            with open(path, errors="replace") as f:
                for line in f:
                    m = rx.search(line)
                    if m:
                        return m
        except FileNotFoundError:
            pass
        if proc is not None and proc.poll() is not None:
            return None
        time.sleep(0.02)
    return None


def reported_stored(log):
    ids = set()
    with open(log, errors="replace") as f:
        for line in f:
            m = re.search(r"keyframes stored: ([0-9 ]+) \(in ", line)
            if m:
                ids.update(int(x) for x in m.group(1).split())
    return ids


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bin")
    ap.add_argument("map_check")
    ap.add_argument("work")
    ap.add_argument("--kills", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--port", type=int, default=5597)
    a = ap.parse_args()
    rnd = random.Random(a.seed)
    os.makedirs(a.work, exist_ok=True)
    bin_ = os.path.abspath(a.bin)
    work = os.path.abspath(a.work)
    for name in ("remote", "console"):
        if not os.path.exists(f"{work}/{name}.key"):
            subprocess.run([f"{bin_}/pd-diag", "keygen", f"{work}/{name}"], check=True, stdout=subprocess.DEVNULL)
    endpoint = f"tcp://127.0.0.1:{a.port}"
    console_log = f"{work}/console.log"
    console = subprocess.Popen(
        [f"{bin_}/pd-console", "--key", f"{work}/console.key", "--server-key", f"{work}/remote.pub", "--connect",
         endpoint, "--duration", "100000", "--connect-timeout", "120", "--out", f"{work}/console-out"],
        stdout=subprocess.DEVNULL, stderr=open(console_log, "w"))
    failures = []
    total_reported = 0
    map_path = None
    try:
        for run in range(a.kills):
            if run % 5 == 0:
                map_path = f"{work}/map{run // 5}/remote.map"
                os.makedirs(os.path.dirname(map_path), exist_ok=True)
            log = f"{work}/remote-{run}.log"
            remote = subprocess.Popen(
                [f"{bin_}/pd-remote", "--key", f"{work}/remote.key", "--allow", f"{work}/console.pub", "--listen",
                 endpoint, "--map", map_path, "--status-every", "0"],
                stdout=subprocess.DEVNULL, stderr=open(log, "w"))
            if not wait_for(log, r"pd-remote: link up", 60, remote):
                failures.append(f"run {run}: pd-remote did not serve the console (see {log})")
                remote.kill()
                remote.wait()
                break
            time.sleep(rnd.uniform(0.3, 3.0))
            remote.send_signal(signal.SIGKILL)
            remote.wait()
            reported = reported_stored(log)
            total_reported += len(reported)
            check = subprocess.run([a.map_check, map_path], capture_output=True, text=True)
            if check.returncode != 0:
                failures.append(f"run {run}: the map does not read after the kill: {check.stderr.strip()}")
                break
            loaded = set(int(x) for x in check.stdout.split()[3:])
            lost = reported - loaded
            print(f"run {run}: {len(reported)} reported stored, {len(loaded)} in the map after the kill"
                  f"{', LOST ' + str(sorted(lost)) if lost else ''}")
            if lost:
                failures.append(f"run {run}: keyframes {sorted(lost)} were reported stored and are not in the map")
                break
    finally:
        console.send_signal(signal.SIGINT)
        try:
            console.wait(timeout=30)
        except subprocess.TimeoutExpired:
            console.kill()
            console.wait()
    if not failures and total_reported == 0:
        failures.append("no run stored a keyframe before its kill: the test tested nothing (see the logs in " + work + ")")
    for f in failures:
        print("remote_kill_test: FAIL: " + f)
    if failures:
        return 1
    print(f"remote_kill_test: {a.kills} kills, {total_reported} keyframes reported stored, none lost")
    return 0


if __name__ == "__main__":
    sys.exit(main())
