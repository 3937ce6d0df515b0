#!/usr/bin/env python3
"""Describes the machine a benchmark runs on, as a Markdown list, read at run time.

usage: machine.py [BUILD_DIR]

CPU model and vector extensions from /proc/cpuinfo, cores, memory, kernel, the
operating system, the compiler of BUILD_DIR (its CMakeCache.txt), the versions
of the Debian packages the numbers depend on, the load average and the date.
The generated benchmark pages start with this list, so every table says where
its numbers come from.
"""
import datetime
import os
import platform
import re
import subprocess
import sys

# The libraries whose versions change the numbers (solvers, BLAS, ordering, the peer).
PACKAGES = ["libsuitesparse-dev", "libopenblas0-pthread", "libmetis-dev", "libeigen3-dev",
            "libcgal-dev"]


def read(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return ""


def cpu():
    info = read("/proc/cpuinfo")
    model = re.search(r"^model name\s*:\s*(.*)$", info, re.M)
    flags = re.search(r"^flags\s*:\s*(.*)$", info, re.M)
    have = set(flags.group(1).split()) if flags else set()
    vector = [f for f in ("avx2", "fma", "avx512f") if f in have]
    name = model.group(1).strip() if model else platform.processor() or "unknown"
    return name + (f" ({', '.join(vector)})" if vector else "")


def memory():
    m = re.search(r"^MemTotal:\s*(\d+) kB", read("/proc/meminfo"), re.M)
    return f"{int(m.group(1)) / 2**20:.1f} GiB" if m else "unknown"


def os_name():
    m = re.search(r'^PRETTY_NAME="?([^"\n]*)"?', read("/etc/os-release"), re.M)
    return m.group(1) if m else platform.system()


def compiler(build_dir):
    cache = read(os.path.join(build_dir, "CMakeCache.txt")) if build_dir else ""
    m = re.search(r"^CMAKE_CXX_COMPILER:\w+=(.*)$", cache, re.M)
    exe = m.group(1) if m else "c++"
    try:
        out = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout
        return out.splitlines()[0] if out else exe
    except OSError:
        return exe


def packages():
    out = []
    for p in PACKAGES:
        r = subprocess.run(["dpkg-query", "-W", "-f=${Version}", p], capture_output=True, text=True)
        if r.returncode == 0 and r.stdout:
            out.append(f"{p} {r.stdout}")
    return ", ".join(out) or "unknown"


def describe(build_dir):
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return "\n".join([
        f"- CPU: {cpu()}, {os.cpu_count()} logical cores",
        f"- Memory: {memory()}",
        f"- System: {os_name()}, Linux {platform.release()}",
        f"- Compiler: {compiler(build_dir)}",
        f"- Libraries: {packages()}",
        f"- Load average at the start (1, 5, 15 min): {load}",
        f"- Date: {now}",
    ])


if __name__ == "__main__":
    print(describe(sys.argv[1] if len(sys.argv) > 1 else ""))
