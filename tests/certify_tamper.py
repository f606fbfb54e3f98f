#!/usr/bin/env python3
"""certify --check against forged and malformed certificates (issue 28, items 2, 3 and 6).

A small genuine certificate (k_l = 0.01: certified, refuted and undecided boxes, hundreds of
counterexamples) is made once. Then every field of it is changed in turn, one at a time, and
the checker must refuse the forgery naming the field -- except the statistics of the run that
made it, which it says it does not re-prove (and must then still accept). Malformed files
(wrong sizes, wrong types, deep nesting, a FIFO, a folder) must exit 2 with the field named,
never crash or hang.

usage: certify_tamper.py FTSTUNE SOURCE_DIR
"""
import copy
import json
import os
import re
import subprocess
import sys
import tempfile

FT, SRC = sys.argv[1], sys.argv[2]
PROBLEM = os.path.join(SRC, "problems", "hover-attitude-certify.toml")
SETS = ["--set", "discrete.kl=0.01", "--set", "certify.max_boxes=2000", "--set", "certify.samples=2000"]
# what the checker does not re-prove (it prints this list): changing them keeps the verdict
STATISTICS = {"seconds", "boxes_per_second", "threads", "invalid_evaluations", "versions", "problem.source"}

failures = 0
checks = 0


def run(args, timeout=120):
    p = subprocess.run([FT] + args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout)
    return p.returncode, p.stdout.decode(errors="replace")


def expect(name, ok, out=""):
    global failures, checks
    checks += 1
    if not ok:
        failures += 1
        print("FAIL", name)
        print("\n".join(out.splitlines()[-6:]))


def is_statistic(path):
    # a counterexample's dV_enclosure is checked to be true (lower bound >= 0, meeting MPFI's
    # enclosure at the point); a wider upper bound is still true
    if re.fullmatch(r"counterexamples\[\d+\]\.dV_enclosure\[1\]", path):
        return True
    return any(path == s or path.startswith(s + ".") for s in STATISTICS)


def expected_name(path):
    """The name the refusal must carry: the path up to and including its first index."""
    if path.startswith("tree["):
        return "tree"  # a changed tree is found where it no longer gives the boxes
    m = re.match(r"^([^\[]*\[\d+\])", path)
    return m.group(1) if m else path


def leaves(j, path=""):
    """Every scalar field's path, with the big arrays sampled (first, last, one refuted box)."""
    if isinstance(j, dict):
        for k, v in j.items():
            if path == "" and k == "problem_toml":
                continue
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(j, list):
        idx = range(len(j))
        if path in ("boxes", "tree", "counterexamples"):
            idx = sorted({0, len(j) - 1} | ({next(i for i, b in enumerate(j) if b["verdict"] == "refuted")}
                                            if path == "boxes" else set()))
        for i in idx:
            yield from leaves(j[i], f"{path}[{i}]")
    else:
        yield path


def get_parent(j, path):
    parts = re.findall(r"[^.\[\]]+|\[\d+\]", path)
    for p in parts[:-1]:
        j = j[int(p[1:-1])] if p.startswith("[") else j[p]
    last = parts[-1]
    return j, (int(last[1:-1]) if last.startswith("[") else last)


def changed(v):
    if isinstance(v, bool):
        return not v
    if isinstance(v, int):
        return v + 1
    if isinstance(v, float):
        return v + 0.25 * abs(v) + 0.125  # never v itself
    if isinstance(v, str):
        return v + "x"
    raise TypeError(v)


with tempfile.TemporaryDirectory() as T:
    good_path = os.path.join(T, "good.json")
    rc, out = run(["certify", PROBLEM] + SETS + ["--json", good_path])
    expect("the genuine certificate is made", rc == 0, out)
    good = json.load(open(good_path))
    rc, out = run(["certify", "--check", good_path])
    expect("the genuine certificate holds", rc == 0 and "certificate holds" in out, out)
    assert any(b["verdict"] == "refuted" for b in good["boxes"]) and good["counterexamples"]

    def check(name, j, want_rc, want_text, extra=()):
        path = os.path.join(T, "t.json")
        with open(path, "w") as f:
            f.write(j if isinstance(j, str) else json.dumps(j))
        try:
            rc, out = run(["certify", "--check", path] + list(extra), timeout=60)
        except subprocess.TimeoutExpired:
            expect(name + ": no hang", False)
            return
        ok = rc in want_rc and (want_text is None or want_text in out) and rc < 128
        expect(f"{name}: exit {rc} (want {sorted(want_rc)}), names {want_text!r}", ok, out)

    # 1. every field in turn (under a sanitizer, FTSTUNE_TEST_SLOWDOWN > 1: every 8th, for time;
    # the release stage changes them all)
    fields = list(leaves(good))
    stride = 8 if int(os.environ.get("FTSTUNE_TEST_SLOWDOWN", "1")) > 1 else 1
    for path in fields[::stride]:
        j = copy.deepcopy(good)
        parent, key = get_parent(j, path)
        parent[key] = changed(parent[key])
        if is_statistic(path):
            check(f"statistic {path} changed: still holds", j, {0}, "certificate holds")
        else:
            check(f"{path} changed", j, {1, 2}, expected_name(path))
    # deleted fields, and one added
    for path in ["counterexamples[0]", "boxes[0]", "tree[0]", "parameters.kl", "fixed.Omegad_x", "problem.discrete.kl",
                 "samples.seed", "fractions.refuted", "region.lower[0]"]:
        j = copy.deepcopy(good)
        parent, key = get_parent(j, path)
        del parent[key]
        check(f"{path} deleted", j, {1, 2}, re.sub(r"\[\d+\]$", "", path.split(".")[0]) if "[" in path else path)
    for extra in [("verified_by", "a referee"), ("rate", {"gamma": 1, "alpha": 0.5}), ("position_V", "V_pos")]:
        j = copy.deepcopy(good)
        j[extra[0]] = extra[1]
        check(f"{extra[0]} added", j, {1, 2}, extra[0])
    # a refuted box relabelled certified, a counterexample's point moved out of its box
    j = copy.deepcopy(good)
    leaf = j["counterexamples"][0]["leaf"]
    j["boxes"][leaf]["verdict"] = "certified"
    check("a refuted box relabelled certified", j, {1}, f"boxes[{leaf}]")
    j = copy.deepcopy(good)
    j["boxes"][leaf]["violated_everywhere"] = True
    check("a refuted box claimed violated everywhere", j, {1}, "violated_everywhere")
    # the problem_toml of another problem (k_l = 0.5): the claims no longer match it
    j = copy.deepcopy(good)
    j["problem_toml"] = re.sub(r"(?m)^kl = .*$", "kl = 0.5", j["problem_toml"], count=1)
    assert j["problem_toml"] != good["problem_toml"]
    check("problem_toml of another problem", j, {1}, "parameters.kl")
    check("problem_toml of another problem, PROBLEM given", j, {1}, "problem_toml", [PROBLEM] + SETS)
    check("the certificate of another problem", good, {1}, "parameters.kl", [PROBLEM])

    # 2. malformed: exit 2 naming the field, never a crash
    def malformed(name, mutate, want):
        j = copy.deepcopy(good)
        mutate(j)
        check(name, j, {2}, want)

    malformed("5 lower bounds instead of 6", lambda j: j["boxes"][0].update(lower=j["boxes"][0]["lower"][:5]), "boxes[0].lower")
    malformed("an empty lower", lambda j: j["boxes"][1].update(lower=[]), "boxes[1].lower")
    malformed("region with 5 bounds", lambda j: j["region"].update(upper=j["region"]["upper"][:5]), "region.upper")
    malformed("a string bound", lambda j: j["boxes"][0]["upper"].__setitem__(0, "0.5"), "boxes[0].upper")
    malformed("lower above upper", lambda j: j["boxes"][0].update(lower=j["boxes"][0]["upper"], upper=j["boxes"][0]["lower"]), "boxes[0].lower")
    malformed("a tree index out of range", lambda j: j["tree"].__setitem__(0, 99), "tree")
    malformed("a huge tree index", lambda j: j["tree"].__setitem__(0, 2**64 - 1), "tree")
    malformed("a leaf index past the boxes", lambda j: j["counterexamples"][0].update(leaf=10**18), "counterexamples[0].leaf")
    malformed("a null dV", lambda j: j["counterexamples"][0].update(dV=None), "counterexamples[0].dV")
    malformed("boxes not an array", lambda j: j.update(boxes={"a": 1}), "boxes")
    malformed("no boxes", lambda j: j.update(boxes=[], tree=[]), "boxes")
    malformed("13 coordinates", lambda j: j.update(coordinates=["x"] * 13), "coordinates")
    malformed("threads 0", lambda j: j.update(threads=0), "threads")
    malformed("boxes_evaluated negative", lambda j: j.update(boxes_evaluated=-5), "boxes_evaluated")
    malformed("boxes_evaluated below the split boxes", lambda j: j.update(boxes_evaluated=3), "boxes_evaluated")
    malformed("seconds negative", lambda j: j.update(seconds=-1.0), "seconds")
    malformed("a verdict unknown", lambda j: j["boxes"][0].update(verdict="proved"), "boxes[0].verdict")
    malformed("a 60 000-part problem_toml header", lambda j: j.update(problem_toml="[" + ".".join(["a"] * 60000) + "]\n"),
              "problem_toml")
    text = json.dumps(good)
    check("an infinite bound", text.replace('"v_min": 1e-06', '"v_min": 1e999', 1), {2}, None)
    check("nested 100 000 deep", "[" * 100000 + "]" * 100000, {2}, "nested more than")
    check("not an object", "[1, 2]", {2}, "not a JSON object")
    check("empty", "", {2}, "not JSON")
    check("truncated", text[: len(text) // 2], {2}, "not JSON")
    fifo = os.path.join(T, "fifo.json")
    os.mkfifo(fifo)
    try:
        rc, out = run(["certify", "--check", fifo], timeout=20)
        expect("a FIFO: refused at once", rc == 2 and "FIFO" in out, out)
    except subprocess.TimeoutExpired:
        expect("a FIFO: refused at once (it hung)", False)
    rc, out = run(["certify", "--check", T])
    expect("a folder: refused", rc == 2 and "folder" in out and "basic_ios" not in out, out)

print(f"certify_tamper: {checks - failures} of {checks} checks passed ({len(fields[::stride])} of {len(fields)} fields changed in turn)")
sys.exit(1 if failures else 0)
