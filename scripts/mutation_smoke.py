"""Driver of scripts/mutation-smoke.sh (standard library only).

A mutant is one exact replacement in one tracked file (scripts/mutants.txt). The old text must
occur exactly once, else the list is out of date and the run stops before building anything.
Each mutant: the file is changed, the old test binary deleted, ftstune_tests rebuilt and run
with a JUnit report; the mutant is killed when a test case fails (or the binary crashes or
times out), stillborn when it does not compile. The file is then restored (its dependents are
rebuilt from ccache on the next build).
"""

import argparse
import os
import shutil
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Mutant:
    name: str
    path: str
    why: str = ""
    old: str = ""
    new: str = ""
    line: int = 0  # where it is declared in mutants.txt


@dataclass
class Outcome:
    mutant: Mutant
    status: str  # killed, survived, stillborn, timeout
    failing: list = field(default_factory=list)
    seconds: float = 0.0


def parse_mutants(text, where):
    """Blocks of `@ name path`, optional `# why` lines, one `- old` and one `+ new` line."""
    mutants, cur = [], None
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.rstrip("\n")
        if not line.strip():
            continue
        if line.startswith("#") and (cur is None or cur.new):
            cur = None  # a comment after a complete block: between blocks
            continue
        if line.startswith("@ "):
            parts = line[2:].split()
            if len(parts) != 2:
                raise SystemExit(f"{where}:{n}: a mutant starts with '@ name path', got: {line}")
            cur = Mutant(parts[0], parts[1], line=n)
            mutants.append(cur)
        elif cur is None:
            raise SystemExit(f"{where}:{n}: text before the first '@ name path' line: {line}")
        elif line.startswith("# "):
            cur.why += (" " if cur.why else "") + line[2:].strip()
        elif line.startswith("- "):
            if cur.old:
                raise SystemExit(f"{where}:{n}: mutant {cur.name} has two '- ' lines")
            cur.old = line[2:]
        elif line.startswith("+ "):
            if cur.new:
                raise SystemExit(f"{where}:{n}: mutant {cur.name} has two '+ ' lines")
            cur.new = line[2:]
        else:
            raise SystemExit(f"{where}:{n}: expected '# ', '- ' or '+ ' in mutant {cur.name}: {line}")
    names = set()
    for m in mutants:
        if not m.old or not m.new or m.old == m.new:
            raise SystemExit(f"{where}:{m.line}: mutant {m.name} needs a '- old' and a different '+ new' line")
        if m.name in names:
            raise SystemExit(f"{where}:{m.line}: mutant name {m.name} is used twice")
        names.add(m.name)
    return mutants


def check_applies(mutants, src):
    bad = []
    for m in mutants:
        p = src / m.path
        if not p.is_file():
            bad.append(f"{m.name}: {m.path} does not exist")
            continue
        count = p.read_bytes().count(m.old.encode())
        if count != 1:
            bad.append(f"{m.name}: the old text occurs {count} times in {m.path} (must be once): {m.old.strip()}")
    if bad:
        raise SystemExit("mutants that no longer apply (edit scripts/mutants.txt):\n  " + "\n  ".join(bad))


def run(cmd, log, timeout=None, cwd=None):
    with open(log, "w") as f:
        try:
            return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, timeout=timeout, cwd=cwd).returncode
        except subprocess.TimeoutExpired:
            return None


def copy_tree(src):
    """The tracked files (as in the working tree) into src/. Only a file whose bytes differ is
    written, with a new mtime: the build redoes what changed and nothing else (a file restored
    after a mutant is newer than the objects built from the mutant, so they rebuild too)."""
    names = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True).stdout
    for name in names.decode().split("\0"):
        if not name or not (ROOT / name).is_file():
            continue
        data = (ROOT / name).read_bytes()
        dest = src / name
        if dest.is_file() and dest.read_bytes() == data:
            continue
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_bytes(data)
        shutil.copymode(ROOT / name, dest)


def failing_cases(report):
    try:
        tree = ET.parse(report)
    except (ET.ParseError, FileNotFoundError):
        return None
    out = []
    for case in tree.iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            out.append(case.get("name", "?"))
    return out


def main():
    ap = argparse.ArgumentParser(description="Mutation smoke run of the Catch2 suite")
    ap.add_argument("--scratch", default=os.environ.get("FTSTUNE_MUTATION_DIR", "/tmp/ftstune-mutation"),
                    help="scratch folder (kept between runs: its build and ccache make a re-run fast)")
    ap.add_argument("--mutants", default=str(ROOT / "scripts" / "mutants.txt"))
    ap.add_argument("--only", default="", help="comma-separated mutant names")
    ap.add_argument("--list", action="store_true", help="check that the mutants apply, list them and exit")
    ap.add_argument("--timeout", type=float, default=900, help="seconds a mutated suite may run (then: killed, timeout)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    args = ap.parse_args()

    mutants = parse_mutants(Path(args.mutants).read_text(), args.mutants)
    if args.only:
        wanted = [w for w in args.only.split(",") if w]
        if not wanted:
            print("--only: an empty selection", file=sys.stderr)
            return 2
        unknown = [w for w in wanted if w not in {m.name for m in mutants}]
        if unknown:
            print(f"--only: no mutant named {', '.join(unknown)}", file=sys.stderr)
            return 2
        mutants = [m for m in mutants if m.name in wanted]
    if args.list:
        check_applies(mutants, ROOT)
        for m in mutants:
            print(f"{m.name:28s} {m.path}: {m.why}")
        return 0
    if shutil.which("ccache") is None:
        print("warning: ccache not found: every mutant rebuilds from scratch", file=sys.stderr)

    scratch = Path(args.scratch).resolve()
    src, build, logs = scratch / "src", scratch / "build", scratch / "logs"
    revision = tree_revision()  # what the copy holds, recorded before it is taken
    copy_tree(src)
    check_applies(mutants, src)
    logs.mkdir(parents=True, exist_ok=True)
    binary = build / "tests" / "ftstune_tests"
    build_cmd = ["cmake", "--build", str(build), "--target", "ftstune_tests", "-j", str(args.jobs)]
    started = time.time()

    if run(["cmake", "-S", str(src), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
            "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG"], logs / "configure.log") != 0:
        print(f"configure failed: {logs / 'configure.log'}", file=sys.stderr)
        return 2
    print(f"building the unmutated suite in {build} ...", flush=True)
    if run(build_cmd, logs / "baseline-build.log") != 0:
        print(f"the unmutated tree does not build: {logs / 'baseline-build.log'}", file=sys.stderr)
        return 2
    t0 = time.time()
    rc = run([str(binary), "-r", "junit", "-o", str(logs / "baseline.xml")], logs / "baseline-run.log",
             timeout=args.timeout, cwd=build)
    if rc != 0:
        print(f"the unmutated suite fails (exit {rc}): {logs / 'baseline-run.log'}", file=sys.stderr)
        return 2
    print(f"unmutated suite passes ({time.time() - t0:.0f} s); {len(mutants)} mutants", flush=True)

    outcomes = []
    report_path = scratch / "results.md"
    header = f"{revision}, {'only ' + args.only if args.only else 'every mutant'}"
    for i, m in enumerate(mutants, 1):
        path = src / m.path
        original = path.read_bytes()
        t0 = time.time()
        o = None
        try:
            path.write_bytes(original.replace(m.old.encode(), m.new.encode(), 1))
            if binary.exists():
                binary.unlink()
            if run(build_cmd, logs / f"{m.name}-build.log") != 0:
                o = Outcome(m, "stillborn")
            else:
                report = logs / f"{m.name}.xml"
                if report.exists():
                    report.unlink()
                rc = run([str(binary), "-r", "junit", "-o", str(report)], logs / f"{m.name}-run.log",
                         timeout=args.timeout, cwd=build)
                failing = failing_cases(report) or []
                if rc is None:
                    o = Outcome(m, "timeout", failing)
                elif rc != 0 or failing:
                    why = "no report: a crash" if failing_cases(report) is None else "no failing case reported"
                    o = Outcome(m, "killed", failing or [f"(exit {rc}, {why})"])
                else:
                    o = Outcome(m, "survived")
        finally:
            # a stillborn mutant may leave objects built from it seconds ago: let the clock move
            # past them, so the restored file is newer and they rebuild (from ccache) next time
            if o is None or o.status == "stillborn":
                time.sleep(1.5)
            path.write_bytes(original)
        o.seconds = time.time() - t0
        outcomes.append(o)
        write_report(report_path, header, outcomes, time.time() - started, len(mutants))
        shown = "; ".join(o.failing[:3]) + (f" (+{len(o.failing) - 3})" if len(o.failing) > 3 else "")
        print(f"[{i}/{len(mutants)}] {m.name:28s} {o.status:9s} {o.seconds:5.0f} s  {shown}", flush=True)

    viable = [o for o in outcomes if o.status != "stillborn"]
    killed = [o for o in viable if o.status in ("killed", "timeout")]
    survivors = [o for o in viable if o.status == "survived"]
    stillborn = [o for o in outcomes if o.status == "stillborn"]

    print(f"\nkilled {len(killed)} of {len(viable)}")
    for o in survivors:
        print(f"  survived: {o.mutant.name} ({o.mutant.path}): {o.mutant.why}")
    for o in stillborn:
        print(f"  stillborn (does not compile, fix the list): {o.mutant.name}: {logs / (o.mutant.name + '-build.log')}")
    print(f"results: {scratch / 'results.md'}; logs: {logs}")
    return 0 if not survivors and not stillborn else 1


def tree_revision():
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT, capture_output=True,
                           text=True).stdout.strip()
    return rev + (" (with uncommitted changes)" if dirty else "")


def write_report(path, header, outcomes, seconds, total):
    """The table so far (rewritten after each mutant: an interrupted run says how far it got)."""
    done = "" if len(outcomes) == total else f", interrupted after {len(outcomes)} of {total}"
    killed = sum(o.status in ("killed", "timeout") for o in outcomes)
    viable = sum(o.status != "stillborn" for o in outcomes)
    lines = [f"Run {time.strftime('%Y-%m-%d')} on {header}{done}: killed {killed} of {viable}, "
             f"{seconds / 60:.0f} min, Release -O1 -DNDEBUG (rollout.cpp and the batch kernels -O3), "
             f"{os.cpu_count()} cores.", "",
             "| mutant | file | what it breaks | result | killed by (first three) |", "|---|---|---|---|---|"]
    def cell(text):
        return text.replace("|", "\\|")

    for o in outcomes:
        cases = "; ".join(o.failing[:3]) + (f" (+{len(o.failing) - 3})" if len(o.failing) > 3 else "")
        lines.append(f"| {o.mutant.name} | {o.mutant.path} | {cell(o.mutant.why)} | {o.status} | {cell(cases)} |")
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    try:
        sys.exit(main())
    except SystemExit as e:
        if isinstance(e.code, str):  # a setup error's message (parse errors, mutants that no longer apply)
            print(e.code, file=sys.stderr)
            sys.exit(2)
        raise
