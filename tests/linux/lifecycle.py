#!/usr/bin/python3
"""The vehicle program's life as systemd sees it, on the userspace CAN bus (no kernel CAN needed).

  lifecycle.py AUV_FW AUV_CANHUB AUV_CAN_SIL SCENARIO

auv_fw runs from the vehicle files the simulator writes, under a fake systemd ($NOTIFY_SOCKET is
a datagram socket of this script, $WATCHDOG_USEC is set). Checked: READY=1 arrives; WATCHDOG=1
arrives (kicked only after completed control steps); on SIGTERM the program sends a zero force
command as its last command, then STOPPING=1, prints its summary (stop_signal=15), exits 0.
Free-running (the service's mode, no navigation: safe mode) and in the lockstep SIL while the
vehicle steers with non-zero forces.
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time


def fail(why):
    print("FAIL:", why)
    sys.exit(1)


def wait_for(sock, state, until):
    """Collects notifications until `state` is one of them or the wall-clock limit passes."""
    seen = []
    while time.monotonic() < until:
        sock.settimeout(max(0.01, until - time.monotonic()))
        try:
            msg = sock.recv(4096).decode()
        except socket.timeout:
            break
        seen.extend(msg.split("\n"))
        if state in seen:
            return seen
    fail("no %s from auv_fw (got %s)" % (state, seen))


def force_commands(log, vehicle):
    """(stamp, tau bytes) of each force command of `vehicle` (id 0x120 + index) in a candump log.
    A CAN FD frame: "##", a flags digit, then the payload: 8-byte stamp, 5 x 8-byte tau."""
    out = []
    ident = "%03X##" % (0x120 + vehicle - 1)
    for line in open(log):
        frame = line.split()[2]
        if frame.startswith(ident):
            payload = bytes.fromhex(frame.split("##")[1][1:])
            out.append((int.from_bytes(payload[0:8], "little"), payload[8:48]))
    return out


def notifier(work, name):
    path = os.path.join(work, name)
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    return sock, path


def free_running(fw, hub_exe, work):
    """The service's mode: periodic loop, no navigation (safe mode), SIGTERM."""
    config = os.path.join(work, "vehicle1.toml")
    log = os.path.join(work, "free.log")
    bus = "lifecycle_free_%d" % os.getpid()
    sock, path = notifier(work, "notify_free")
    hub = subprocess.Popen([hub_exe, bus])
    env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="400000")
    env.pop("WATCHDOG_PID", None)
    proc = subprocess.Popen([fw, "--config", config, "--bus", "hub:" + bus, "--out-log", log],
                            env=env, stderr=subprocess.PIPE, text=True)
    try:
        limit = time.monotonic() + 20
        wait_for(sock, "READY=1", limit)
        wait_for(sock, "WATCHDOG=1", limit)
        proc.send_signal(signal.SIGTERM)
        wait_for(sock, "STOPPING=1", limit)
        _, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        hub.terminate()
        hub.wait()
    print(err.strip())
    if proc.returncode != 0:
        fail("free-running: exit status %d after SIGTERM (expected 0)" % proc.returncode)
    if "stop_signal=15" not in err:
        fail("free-running: the summary does not report the SIGTERM")
    steps = int(err.split(" steps=")[1].split()[0])
    force = force_commands(log, 1)
    # One command per step, the last from the stop step (at the last loop step's stamp).
    if len(force) != steps or force[-1][0] != force[-2][0] or any(force[-1][1]):
        fail("free-running: %d steps but %d force commands, or the last is not the stop step's "
             "zero" % (steps, len(force)))
    print("PASS free-running: READY=1, WATCHDOG=1 after steps, %d steps (the last the stop step: "
          "zero command), STOPPING=1, exit 0" % steps)


def lockstep(fw, sil, scenario, work):
    """The SIL over the userspace bus, vehicle 1 stopped by SIGTERM while it is steering."""
    bus = "lifecycle_sil_%d" % os.getpid()
    log = os.path.join(work, "sil.log")
    sock, path = notifier(work, "notify_sil")
    sim = subprocess.Popen([sil, "-s", scenario, "--duration", "120", "-q", "--bus", "hub:" + bus,
                            "--start-hub", "--log", log, "--step-timeout", "2"],
                           stdout=subprocess.DEVNULL, stderr=open(os.path.join(work, "sim.err"), "w"))
    env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="400000")
    env.pop("WATCHDOG_PID", None)
    procs = []
    time.sleep(0.3)  # the hub inside the simulator
    for v in range(1, 5):
        procs.append(subprocess.Popen(
            [fw, "--config", os.path.join(work, "vehicle%d.toml" % v), "--lockstep", "--bus",
             "hub:" + bus, "--out-log", os.path.join(work, "fw%d.log" % v)], env=env if v == 1 else None, stderr=subprocess.PIPE, text=True))
    try:
        limit = time.monotonic() + 30
        wait_for(sock, "READY=1", limit)
        wait_for(sock, "WATCHDOG=1", limit)
        time.sleep(1.0)  # well inside the transient: large forces
        procs[0].send_signal(signal.SIGTERM)
        wait_for(sock, "STOPPING=1", limit)
        _, err = procs[0].communicate(timeout=10)
        # Without vehicle 1's commands the simulator declares it dead after --step-timeout and
        # goes on with the others to the end of the run (120 s of mission time), then closes
        # its log.
        sim.wait(timeout=40)
    finally:
        if sim.poll() is None:
            sim.terminate()
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        sim.wait()
    print(err.strip())
    if procs[0].returncode != 0 or "stop_signal=15" not in err:
        fail("lockstep: vehicle 1 exit status %d after SIGTERM (expected 0)" % procs[0].returncode)
    force = force_commands(log, 1)
    if len(force) < 3 or not any(force[-2][1]) or any(force[-1][1]):
        fail("lockstep: expected non-zero force commands, then a zero one as the last; got %d, "
             "last stamps %s, last zero: %s" % (len(force), [f[0] for f in force[-3:]],
                                                [not any(f[1]) for f in force[-3:]]))
    print("PASS lockstep: vehicle 1 steered (%d non-zero force commands), SIGTERM -> zero "
          "command, STOPPING=1, exit 0" % sum(1 for _, t in force if any(t)))


def main():
    fw, hub_exe, sil, scenario = sys.argv[1:5]
    work = tempfile.mkdtemp(prefix="auv_fw_lifecycle_")
    subprocess.run([sil, "-s", scenario, "-q", "--write-vehicle-files", work], check=True)
    free_running(fw, hub_exe, work)
    lockstep(fw, sil, scenario, work)
    shutil.rmtree(work)


main()
