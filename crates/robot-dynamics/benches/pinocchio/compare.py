#!/usr/bin/env python3
"""Ours against Pinocchio C++ on the shipped UR5 and Panda, same machine,
same states, back to back; prints the markdown table of docs/performance.md.

Usage (from anywhere in the workspace):
    python3 crates/robot-dynamics/benches/pinocchio/compare.py [--runs 2]

Steps:
1. The venv `$PINENV` (default /tmp/pinenv) with the `pin` wheel (headers and
   libpinocchio), `cmeel-eigen` (Eigen headers) and `cmeel-urdfdom-headers`
   (the urdf_model headers Pinocchio's URDF parser includes); created and
   filled with pip if a header is missing.
2. `timing.cpp` compiled with g++ -std=c++17 -O3 -DNDEBUG (no -march, as the
   Rust bench profile), plus the compile definitions of Pinocchio's CMake
   target (template instantiation from libpinocchio_default, Boost MPL
   limits, urdfdom), into <target>/pinocchio-timing.
3. Per run: the C++ program, then
   `cargo bench -p robot-dynamics --bench urdf_arms -- --warm-up-time 1
   --measurement-time 3 --noplot`; ours is criterion's median
   (<target>/criterion/urdf_<arm>/<op>/new/estimates.json), Pinocchio's the
   median of 15 repetitions. Both print the sum of every output over the
   states; the script checks they agree (relative 1e-9), so that both sides
   timed the same model at the same states.
"""

import argparse
import glob
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
CRATE = os.path.normpath(os.path.join(HERE, "..", ".."))
ROBOTS = os.path.join(CRATE, "robots")
ARMS = [("ur5", "UR5"), ("panda", "Panda")]
# (our criterion function, Pinocchio's function, table label)
OPS = [
    ("M", "crba", "M (`crba`)"),
    ("V", "coriolis", "V (`computeCoriolisMatrix`)"),
    ("G", "gravity", "G (`computeGeneralizedGravity`)"),
    ("forward", "aba", "forward dynamics (`aba`)"),
    ("inverse", "rnea", "inverse dynamics (`rnea`)"),
]
PACKAGES = ["pin", "numpy", "cmeel-eigen", "cmeel-urdfdom-headers"]
DEFINES = [
    "NDEBUG",
    "BOOST_MPL_LIMIT_LIST_SIZE=30",
    "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "BOOST_FUSION_INVOKE_MAX_ARITY=12",
    "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
    "PINOCCHIO_WITH_URDFDOM",
    "PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3",
    "PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0",
    "PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0",
]


def prefix(venv):
    found = glob.glob(os.path.join(venv, "lib", "python3*", "site-packages", "cmeel.prefix"))
    return found[0] if found else None


def ensure_venv(venv):
    p = prefix(venv)
    headers = ["pinocchio/parsers/urdf.hpp", "eigen3/Eigen/Core", "urdfdom_headers/urdf_model/model.h"]
    if p and all(os.path.exists(os.path.join(p, "include", h)) for h in headers):
        return p
    if not os.path.exists(os.path.join(venv, "bin", "python")):
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    subprocess.run([os.path.join(venv, "bin", "pip"), "install", "-q"] + PACKAGES, check=True)
    return prefix(venv)


def compile_timing(p, out):
    inc = ["include", "include/eigen3", "include/urdfdom_headers", "include/urdfdom"]
    cmd = (
        ["g++", "-std=c++17", "-O3"]
        + ["-D" + d for d in DEFINES]
        + ["-I" + os.path.join(p, i) for i in inc]
        + [os.path.join(HERE, "timing.cpp"), "-o", out]
        + ["-L" + os.path.join(p, "lib"), "-Wl,-rpath," + os.path.join(p, "lib")]
        + ["-lpinocchio_default", "-lpinocchio_parsers"]
    )
    src = os.path.join(HERE, "timing.cpp")
    if not os.path.exists(out) or os.path.getmtime(out) < os.path.getmtime(src):
        print("compiling:", " ".join(cmd), file=sys.stderr)
        subprocess.run(cmd, check=True)


def parse(lines, kind):
    out = {}
    for line in lines:
        w = line.split()
        if len(w) == 4 and w[0] == kind:
            out[(w[1], w[2])] = float(w[3])
    return out


def one_run(timing, target):
    args = [timing]
    for arm, _ in ARMS:
        args += [arm, os.path.join(ROBOTS, arm + ".urdf")]
    cpp = subprocess.run(args, check=True, capture_output=True, text=True).stdout.splitlines()
    rust = subprocess.run(
        ["cargo", "bench", "-p", "robot-dynamics", "--bench", "urdf_arms", "--",
         "--warm-up-time", "1", "--measurement-time", "3", "--noplot"],
        cwd=CRATE, check=True, capture_output=True, text=True,
    )
    rust_checks = parse(rust.stderr.splitlines() + rust.stdout.splitlines(), "check")
    cpp_checks = parse(cpp, "check")
    for key, want in cpp_checks.items():
        got = rust_checks.get(key)
        if got is None or abs(got - want) > 1e-9 * max(1.0, abs(want)):
            sys.exit(f"check {key}: ours {got}, Pinocchio {want}: not the same model or states")
    pin_ns = parse(cpp, "time")
    ours = {}
    for arm, _ in ARMS:
        for op, pin_op, _ in OPS:
            path = os.path.join(target, "criterion", f"urdf_{arm}", op, "new", "estimates.json")
            with open(path) as f:
                ours[(arm, pin_op)] = json.load(f)["median"]["point_estimate"]
    return ours, pin_ns


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--venv", default=os.environ.get("PINENV", "/tmp/pinenv"))
    a = ap.parse_args()
    meta = json.loads(subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=CRATE, check=True, capture_output=True, text=True).stdout)
    target = meta["target_directory"]
    p = ensure_venv(a.venv)
    timing = os.path.join(target, "pinocchio-timing")
    compile_timing(p, timing)
    runs = [one_run(timing, target) for _ in range(a.runs)]
    load = os.getloadavg()[0]
    print(f"{a.runs} runs, C++ then Rust each; load average {load:.1f}; ns per call\n")
    head = "| op |"
    rule = "|---|"
    for _, label in ARMS:
        head += f" {label} ours | {label} Pinocchio | ratio |"
        rule += "--:|--:|--:|"
    print(head)
    print(rule)
    for _, pin_op, label in OPS:
        row = f"| {label} |"
        for arm, _ in ARMS:
            o = [r[0][(arm, pin_op)] for r in runs]
            q = [r[1][(arm, pin_op)] for r in runs]
            ratio = [x / y for x, y in zip(o, q)]
            row += " {} | {} | {} |".format(
                " / ".join(f"{x:.0f}" for x in o),
                " / ".join(f"{x:.0f}" for x in q),
                " / ".join(f"{x:.2f}" for x in ratio),
            )
        print(row)


if __name__ == "__main__":
    main()
