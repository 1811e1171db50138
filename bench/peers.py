#!/usr/bin/env python3
"""smap's batch optimum against its peers on the same pose graphs (docs/BENCH.md, "Peers").

Times, on every shared g2o pose graph, the process wall time of

  smap         smap solve GRAPH --solver batch -o OUT.g2o -q
  ceres        Ceres 2.1.0 examples/slam: pose_graph_2d / pose_graph_3d --input GRAPH
  g2o          g2o -i 30 -solver gn_var_cholmod -summary SUMMARY -o OUT.g2o GRAPH
  gtsam        bench/peers/gtsam_driver GRAPH OUT.g2o (lago / InitializePose3, then
               Gauss-Newton; its own start + optimiser time is the figure compared)

as the median of --reps runs (at least --min-reps on a dataset that has used its --budget of
seconds), the programs alternating within each repetition (the order rotates from one
repetition to the next), and scores every output with smap's one objective
(`smap info --json`: chi² in g2o's errors, datasets/objective.h). The peers are not part of
smap: give their paths by option or environment variable; an absent one is skipped, with a
message. The table goes into the `peers` block of bench/RESULTS.md (between
`<!-- bench/run:begin peers -->` and `<!-- bench/run:end peers -->`), with the machine,
the command and the date; the raw runs go to OUT/runs.jsonl.

Exit code 0 when every run that was attempted succeeded, 1 when one failed or timed out (it
is recorded and reported), 2 on bad arguments or a missing smap.
"""

import argparse
import datetime
import hashlib
import json
import os
import pathlib
import platform
import re
import shlex
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
PROGRAMS = ("smap", "ceres", "g2o", "gtsam")
LABEL = {"smap": "smap", "ceres": "Ceres example", "g2o": "g2o GN-30", "gtsam": "GTSAM GN"}
# Option name, environment variable and what it is, per executable.
EXECUTABLES = {
    "smap": ("--smap", "SMAP", "the smap CLI (default build/compare/cli/smap)"),
    "ceres2d": ("--ceres-2d", "CERES_POSE_GRAPH_2D", "Ceres 2.1.0 examples/slam pose_graph_2d"),
    "ceres3d": ("--ceres-3d", "CERES_POSE_GRAPH_3D", "Ceres 2.1.0 examples/slam pose_graph_3d"),
    "g2o": ("--g2o", "G2O", "the g2o CLI of g2o 20241228_git"),
    "gtsam": ("--gtsam-driver", "GTSAM_DRIVER", "bench/peers/gtsam_driver.cc built against GTSAM 4.2.0"),
}
VERTEX_FIELDS = {"VERTEX_SE2": 3, "VERTEX_SE3:QUAT": 7}


class BenchError(Exception):
    """Bad input or a missing program: one line on stderr, exit 2."""


def note(message):
    print(f"bench/peers.py: {message}", file=sys.stderr, flush=True)


# --- Datasets ------------------------------------------------------------------------------


def scan_graph(path):
    """Tags per line of a g2o file: (dimension or None, has vertices, comment lines, problem)."""
    dims, vertices, comments = set(), 0, 0
    with open(path, encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            fields = line.split()
            if not fields:
                continue
            tag = fields[0]
            if tag.startswith("#"):
                comments += 1
            elif tag in ("VERTEX_SE2", "EDGE_SE2"):
                dims.add(2)
                vertices += tag.startswith("VERTEX")
            elif tag in ("VERTEX_SE3:QUAT", "EDGE_SE3:QUAT"):
                dims.add(3)
                vertices += tag.startswith("VERTEX")
            else:
                return None, vertices, comments, f"line {number}: {tag} (the peers read pose graphs only)"
    if len(dims) != 1:
        return None, vertices, comments, "2-D and 3-D poses in one file" if dims else "no poses"
    if vertices == 0:
        return None, 0, comments, "no vertex lines (the Ceres examples and g2o need a start)"
    return dims.pop(), vertices, comments, None


def default_datasets(data_dir):
    """Every g2o pose graph of 2d/ and 3d/ except the ground truths, by name."""
    names = []
    for sub in ("2d", "3d"):
        for path in sorted((data_dir / sub).glob("*.g2o")):
            if "groundtruth" not in path.name:
                names.append(f"{sub}/{path.name}")
    return names


def resolve_dataset(name, data_dir):
    """`2d/intel.g2o`, `intel.g2o`, `intel` or a path → (display name, absolute path)."""
    candidates = [pathlib.Path(name), data_dir / name]
    for sub in ("2d", "3d"):
        candidates += [data_dir / sub / name, data_dir / sub / f"{name}.g2o"]
    for candidate in candidates:
        if candidate.is_file():
            path = candidate.resolve()
            try:
                shown = path.relative_to(data_dir.resolve()).as_posix()
            except ValueError:
                shown = str(candidate)
            return shown, path
    raise BenchError(f"dataset '{name}' not found (looked under {data_dir}/2d and {data_dir}/3d)")


# --- Running one program -------------------------------------------------------------------


def run_timed(command, cwd, timeout):
    """Runs COMMAND in CWD: wall seconds, CPU seconds of the child, peak RSS, exit, stdout, stderr.
    The wait blocks (no polling, so the wall time is the process's own); a timer kills the
    process group when the timeout passes."""
    out_path, err_path = pathlib.Path(cwd) / "stdout.txt", pathlib.Path(cwd) / "stderr.txt"
    killed = threading.Event()

    def kill(pid):
        killed.set()
        try:
            os.killpg(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        start = time.perf_counter()
        process = subprocess.Popen(command, cwd=cwd, stdout=out, stderr=err, start_new_session=True)
        timer = threading.Timer(timeout, kill, (process.pid,))
        timer.start()
        _, raw, usage = os.wait4(process.pid, 0)
        wall = time.perf_counter() - start
        timer.cancel()
    process.returncode = os.waitstatus_to_exitcode(raw)
    status = "timeout" if killed.is_set() else "ok" if process.returncode == 0 else "failed"
    return {"status": status, "wall_s": wall, "exit": None if killed.is_set() else process.returncode,
            "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_kib": usage.ru_maxrss,
            "stdout": out_path.read_text(errors="replace"), "stderr": err_path.read_text(errors="replace")}


def last_line(text):
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1].strip() if lines else ""


def parse_smap(stdout):
    details = {}
    if m := re.search(r"^iterations\s+(\d+)", stdout, re.M):
        details["iterations"] = int(m.group(1))
    if m := re.search(r"^converged\s+(\S+)", stdout, re.M):
        details["converged"] = m.group(1) == "yes"
    if m := re.search(r"^chi2\s+\S+ -> (\S+)", stdout, re.M):
        details["own_chi2"] = float(m.group(1))
    if m := re.search(r"^start\s+(.+)$", stdout, re.M):
        details["start"] = m.group(1).strip()
    # "time T s (start S s; …)": T is Ceres' total, S the start; their sum is the scope of
    # the GTSAM driver's start + optimiser time (neither reads nor writes a file).
    if m := re.search(r"^time\s+(\S+) s \(start (\S+) s", stdout, re.M):
        details["start_plus_optimizer_s"] = float(m.group(1)) + float(m.group(2))
    return details


def parse_ceres(stdout):
    details = {}
    if m := re.search(r"^Minimizer iterations\s+(\d+)", stdout, re.M):
        details["iterations"] = int(m.group(1))
    if m := re.search(r"^Termination:\s+(\S+)", stdout, re.M):
        details["termination"] = m.group(1)
    if m := re.search(r"^Final\s+(\S+)", stdout, re.M):
        # Ceres' cost is ½ Σ of its own whitened residuals: not smap's objective.
        details["own_cost"] = float(m.group(1))
    return details


def parse_g2o(summary_path):
    details = {"iterations": 30}
    if summary_path.is_file():
        text = summary_path.read_text(errors="replace")
        if m := re.search(r"final_chi\W+([-+0-9.eE]+)", text):
            details["own_chi2"] = float(m.group(1))
    return details


def parse_gtsam(stdout):
    details = {}
    for line in stdout.splitlines():
        key, _, value = line.partition(" ")
        if key in ("read_s", "start_s", "optimizer_s", "initial_error", "final_error"):
            details[key] = float(value)
        elif key in ("iterations", "dimension"):
            details[key] = int(value)
        elif key == "start":
            details[key] = value.strip()
    if "start_s" in details and "optimizer_s" in details:
        details["start_plus_optimizer_s"] = details["start_s"] + details["optimizer_s"]
    return details


# --- Scoring -------------------------------------------------------------------------------


def read_vertex_values(path, dimension, ceres_format):
    """id → value fields from a program's output: g2o vertex lines, or the Ceres examples'
    poses_optimized.txt (`id x y yaw` / `id x y z qx qy qz qw`)."""
    want = "VERTEX_SE2" if dimension == 2 else "VERTEX_SE3:QUAT"
    count = VERTEX_FIELDS[want]
    values = {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            fields = line.split()
            if ceres_format:
                if not fields:
                    continue
                id_token, rest = fields[0], fields[1:]
            else:
                if not fields or fields[0] != want:
                    continue
                id_token, rest = fields[1], fields[2:]
            if len(rest) != count:
                raise BenchError(f"{path}:{number}: {len(rest)} values, expected {count}")
            values[id_token] = rest
    return values


def merge_estimate(original, values, out_path):
    """The original file with each vertex line's values replaced by the program's, so that every
    output is scored against the same, unrounded edges. A vertex the output lacks is an error."""
    missing = []
    with open(original, encoding="utf-8") as f, open(out_path, "w", encoding="utf-8") as out:
        for line in f:
            fields = line.split()
            if fields and fields[0] in VERTEX_FIELDS:
                if fields[1] not in values:
                    missing.append(fields[1])
                    continue
                line = " ".join([fields[0], fields[1], *values[fields[1]]]) + "\n"
            out.write(line)
    if missing:
        raise BenchError(f"the output lacks {len(missing)} of the vertices (first: {missing[0]})")


def round_values(values, digits):
    return {k: [f"{float(v):.{digits}g}" for v in fields] for k, fields in values.items()}


def smap_info(smap, path):
    r = subprocess.run([smap, "info", "--json", str(path)], capture_output=True, text=True)
    if r.returncode != 0:
        raise BenchError(last_line(r.stderr) or f"smap info exited with {r.returncode}")
    return json.loads(r.stdout)


def score(smap, program, original, dimension, work, scored_path):
    """chi² of a run's output by smap's objective, and of smap's own estimate printed to six
    significant digits (what the Ceres examples and g2o print), as a reference."""
    if program == "ceres":
        values = read_vertex_values(work / "poses_optimized.txt", dimension, True)
    else:
        values = read_vertex_values(work / "out.g2o", dimension, False)
    merge_estimate(original, values, scored_path)
    result = {"chi2": smap_info(smap, scored_path)["chi2"]}
    if program == "smap":
        rounded = scored_path.with_name(scored_path.stem + "_6digits.g2o")
        merge_estimate(original, round_values(values, 6), rounded)
        result["chi2_6_digits"] = smap_info(smap, rounded)["chi2"]
    return result


# --- The sweep -----------------------------------------------------------------------------


def command_for(program, exe, graph, work):
    if program == "smap":
        return [exe, "solve", str(graph), "--solver", "batch", "-o", str(work / "out.g2o"), "-q"]
    if program == "ceres":
        return [exe, f"--input={graph}"]
    if program == "g2o":
        return [exe, "-i", "30", "-solver", "gn_var_cholmod", "-summary", str(work / "summary.txt"),
                "-o", str(work / "out.g2o"), str(graph)]
    return [exe, str(graph), str(work / "out.g2o")]


def run_dataset(args, exes, name, path, runs_file):
    dimension, vertices, comments, problem = scan_graph(path)
    record = {"dataset": name, "path": str(path), "dimension": dimension, "runs": {}}
    if problem:
        record["skipped"] = problem
        note(f"{name}: skipped: {problem}")
        return record
    try:
        info = smap_info(exes["smap"], path)
    except BenchError as e:
        record["skipped"] = f"smap info: {e}"
        note(f"{name}: skipped: smap info: {e}")
        return record
    record.update(nodes=info["nodes"], edges=info["edges"], start_chi2=info["chi2"])
    programs = [p for p in PROGRAMS if exe_for(exes, p, dimension)]
    # The Ceres examples' reader stops at the first tag it does not know, a comment included:
    # it gets the same file without its comment lines.
    ceres_input = path
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="peers-", dir=args.out))
    if comments and "ceres" in programs:
        ceres_input = scratch / path.name
        with open(path, encoding="utf-8") as f, open(ceres_input, "w", encoding="utf-8") as out:
            out.writelines(line for line in f if not line.lstrip().startswith("#"))
        record["ceres_input"] = f"without its {comments} comment lines"
    dataset_start = time.perf_counter()
    for rep in range(args.reps):
        # A slow dataset stops repeating once it has used its budget and has --min-reps runs:
        # the sweep stays a matter of minutes while the small graphs get every repetition.
        if rep >= args.min_reps and time.perf_counter() - dataset_start > args.budget:
            note(f"{name}: {rep} repetitions in {time.perf_counter() - dataset_start:.0f} s, past the "
                 f"budget of {args.budget:g} s: no more")
            break
        record["reps"] = rep + 1
        order = programs[rep % len(programs):] + programs[:rep % len(programs)]
        for program in order:
            work = scratch / f"{program}-{rep + 1}"
            work.mkdir()
            graph = ceres_input if program == "ceres" else path
            command = command_for(program, exe_for(exes, program, dimension), graph, work)
            r = run_timed(command, work, args.timeout)
            if program == "smap":
                r["details"] = parse_smap(r["stdout"])
            elif program == "ceres":
                r["details"] = parse_ceres(r["stdout"])
            elif program == "g2o":
                r["details"] = parse_g2o(work / "summary.txt")
            else:
                r["details"] = parse_gtsam(r["stdout"])
            if r["status"] == "ok" and rep == 0:
                try:
                    r["score"] = score(exes["smap"], program, path, dimension, work,
                                       scratch / f"{program}-scored.g2o")
                except (BenchError, OSError, json.JSONDecodeError) as e:
                    r["status"], r["reason"] = "failed", f"scoring the output: {e}"
            digest_of = work / ("poses_optimized.txt" if program == "ceres" else "out.g2o")
            if r["status"] == "ok" and not digest_of.is_file():
                # g2o exits 0 when it cannot allocate its solver (a plugin missing) and
                # writes nothing: a failed run, not one to time.
                r["status"] = "failed"
                r["reason"] = (f"exit 0 but no {digest_of.name}: "
                               f"{last_line(r['stderr']) or last_line(r['stdout'])}")
            if r["status"] == "ok":
                r["output_sha256"] = hashlib.sha256(digest_of.read_bytes()).hexdigest()
            elif "reason" not in r:
                r["reason"] = (f"timed out after {args.timeout:g} s" if r["status"] == "timeout"
                               else f"exit {r['exit']}: {last_line(r['stderr']) or last_line(r['stdout'])}")
            row = {"dataset": name, "program": program, "rep": rep + 1, "command": command,
                   **{k: v for k, v in r.items() if k not in ("stdout", "stderr")}}
            runs_file.write(json.dumps(row) + "\n")
            runs_file.flush()
            record["runs"].setdefault(program, []).append(row)
            shown = f"{r['wall_s']:.3f} s" if r["status"] == "ok" else r["reason"]
            note(f"{name} [{rep + 1}/{args.reps}] {program}: {r['status']}, {shown}")
    if not args.keep:
        shutil.rmtree(scratch, ignore_errors=True)
    return record


def exe_for(exes, program, dimension):
    if program == "ceres":
        return exes.get("ceres2d" if dimension == 2 else "ceres3d")
    return exes.get(program)


# --- The table -----------------------------------------------------------------------------


def summary(record, program):
    """Median wall time (for GTSAM: its start + optimiser time) over the successful runs."""
    runs = record["runs"].get(program, [])
    ok = [r for r in runs if r["status"] == "ok"]
    if not runs:
        return None
    if len(ok) < len(runs):
        return {"failed": next(r["reason"] for r in runs if r["status"] != "ok")}
    key = (lambda r: r["details"].get("start_plus_optimizer_s", r["wall_s"])) if program == "gtsam" else (lambda r: r["wall_s"])
    s = {"median_s": statistics.median(key(r) for r in ok),
         "min_s": min(key(r) for r in ok), "max_s": max(key(r) for r in ok),
         "wall_median_s": statistics.median(r["wall_s"] for r in ok),
         "cpu_median_s": statistics.median(r["cpu_s"] for r in ok),
         "details": ok[0]["details"], "score": ok[0].get("score", {}),
         "same_output": len({r.get("output_sha256") for r in ok}) == 1}
    if program == "smap" and all("start_plus_optimizer_s" in r["details"] for r in ok):
        s["inner_median_s"] = statistics.median(r["details"]["start_plus_optimizer_s"] for r in ok)
    for part in ("start_s", "optimizer_s"):
        if all(part in r["details"] for r in ok):
            s[part] = statistics.median(r["details"][part] for r in ok)
    return s


def fmt_s(seconds):
    return f"{seconds:.3f}" if seconds < 10 else f"{seconds:.1f}"


def fmt_rel(value, reference):
    if value is None or reference in (None, 0):
        return "—"
    rel = value / reference - 1
    if abs(rel) < 5e-10:
        return "≈ 0"
    return f"{rel:+.1e}"


def tables(records, reps):
    lines = [
        f"Process wall time in seconds, the median of *runs* runs of each program (at most {reps}; "
        "the programs alternate, their order rotating from one repetition to the next); for GTSAM "
        "the driver's own start + optimiser time (its whole process is in the GTSAM table below), "
        "compared with smap's own start + solve time (the `time` line of its summary: the same "
        "scope, no reading or writing). Ratios below 1 mean smap is faster.",
        "",
        "| dataset | poses | edges | runs | smap s (it.) | Ceres example s (it.) | smap/Ceres | "
        "g2o GN-30 s | smap/g2o | smap start + solve s | GTSAM start + GN s (it.) | smap/GTSAM |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    notes, objective_rows, gtsam_rows, cpu_rows = [], [], [], []
    for rec in records:
        name = pathlib.PurePosixPath(rec["dataset"]).stem
        if "skipped" in rec:
            notes.append(f"`{rec['dataset']}`: not run: {rec['skipped']}.")
            continue
        s = {p: summary(rec, p) for p in PROGRAMS}
        cells = [name, str(rec["nodes"]), str(rec["edges"]), str(rec.get("reps", 0))]
        base = s["smap"]

        def time_cell(p):
            x = s[p]
            if x is None:
                return "absent"
            if "failed" in x:
                notes.append(f"`{rec['dataset']}` {LABEL[p]}: {x['failed']}.")
                return "failed"
            it = x["details"].get("iterations")
            return fmt_s(x["median_s"]) + (f" ({it})" if it is not None and p != "g2o" else "")

        def ratio_cell(p):
            if not base or "failed" in base or not s[p] or "failed" in s[p]:
                return "—"
            mine = base.get("inner_median_s") if p == "gtsam" else base["median_s"]
            return f"{mine / s[p]['median_s']:.2f}" if mine is not None else "—"

        cells.append(time_cell("smap"))
        for p in ("ceres", "g2o", "gtsam"):
            if p == "gtsam":
                inner = base.get("inner_median_s") if base and "failed" not in base else None
                cells.append(fmt_s(inner) if inner is not None else "—")
            cells += [time_cell(p), ratio_cell(p)]
        lines.append("| " + " | ".join(cells) + " |")

        def ok(p):
            return s[p] and "failed" not in s[p]

        cpu = [name, fmt_s(base["cpu_median_s"]) if ok("smap") else "—"]
        for p in ("ceres", "g2o", "gtsam"):
            cpu.append(fmt_s(s[p]["cpu_median_s"]) if ok(p) else "—")
            cpu.append(f"{base['cpu_median_s'] / s[p]['cpu_median_s']:.2f}" if ok(p) and ok("smap") else "—")
        cpu_rows.append("| " + " | ".join(cpu) + " |")

        # Objective row: every output by smap's chi².
        ref = base["score"].get("chi2") if base and "failed" not in base else None
        row = [name, f"{rec['start_chi2']:.10g}", f"{ref:.10g}" if ref is not None else "—"]
        for p in ("ceres", "g2o", "gtsam"):
            x = s[p]
            row.append("—" if not x or "failed" in x else fmt_rel(x["score"].get("chi2"), ref))
        row.append(fmt_rel(base["score"].get("chi2_6_digits"), ref) if ref is not None else "—")
        g2o_own = s["g2o"]["details"].get("own_chi2") if s["g2o"] and "failed" not in s["g2o"] else None
        row.append(fmt_rel(g2o_own, ref) if g2o_own is not None else "—")
        objective_rows.append("| " + " | ".join(row) + " |")

        for p in PROGRAMS:
            x = s[p]
            if not x or "failed" in x:
                continue
            d = x["details"]
            if p == "smap" and d.get("converged") is False:
                notes.append(f"`{rec['dataset']}` smap: not converged.")
            if p == "smap" and ref is not None and "own_chi2" in d and abs(d["own_chi2"] / ref - 1) > 1e-9:
                notes.append(f"`{rec['dataset']}` smap: its summary's chi2 {d['own_chi2']:.10g} differs from its written output's {ref:.10g}.")
            if p == "ceres" and d.get("termination") not in (None, "CONVERGENCE"):
                notes.append(f"`{rec['dataset']}` Ceres example: {d.get('termination')} after {d.get('iterations')} iterations.")
            if p == "gtsam":
                process_ratio = (f"{base['wall_median_s'] / x['wall_median_s']:.2f}"
                                 if base and "failed" not in base else "—")
                gtsam_rows.append(f"| {name} | {d.get('start', '?')} | {fmt_s(x.get('start_s', 0))} | "
                                  f"{fmt_s(x.get('optimizer_s', 0))} | {d.get('iterations')} | "
                                  f"{fmt_s(x['wall_median_s'])} | {process_ratio} |")
            if not x["same_output"]:
                notes.append(f"`{rec['dataset']}` {LABEL[p]}: the output differed between repetitions.")
            if x["max_s"] > 1.5 * x["min_s"] and x["max_s"] - x["min_s"] > 0.02:
                notes.append(f"`{rec['dataset']}` {LABEL[p]}: runs spread {fmt_s(x['min_s'])}–{fmt_s(x['max_s'])} s.")
        if "ceres_input" in rec:
            notes.append(f"`{rec['dataset']}` Ceres example: given the file {rec['ceres_input']} (its reader stops at any unknown tag).")

    lines += [
        "",
        "CPU time (user + system) of each process, median over the same runs: on a loaded machine "
        "it moves less than the wall time. smap's solver runs one thread (batch_ls/solve.h), as do the "
        "Ceres examples, g2o (without OpenMP) and GTSAM (without TBB); all of them factorise on "
        "the BLAS named above. GTSAM's figure is its whole process here.",
        "",
        "| dataset | smap CPU s | Ceres example CPU s | smap/Ceres | g2o CPU s | smap/g2o | "
        "GTSAM CPU s | smap/GTSAM |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        *cpu_rows,
        "",
        "The objective of each output, scored by smap (`smap info --json`: chi² = Σ rᵀΩr in g2o's "
        "errors, on the file's own edges): the start and smap's optimum as values, the peers as "
        "their relative excess over smap's (+ = higher, i.e. worse). The Ceres examples and g2o "
        "print six significant digits: the column *smap at 6 digits* is smap's own optimum printed "
        "so, the excess that printing alone costs; *g2o's own* is the final chi² g2o reports for "
        "its unrounded estimate (`-summary`), scored in the same errors as smap's.",
        "",
        "| dataset | start chi² | smap chi² | Ceres example | g2o GN-30 | GTSAM GN | smap at 6 digits | g2o's own |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        *objective_rows,
    ]
    if gtsam_rows:
        lines += [
            "",
            "GTSAM in detail, medians over the runs: the start, Gauss-Newton, and the whole "
            "process (reading the file and writing the result included) against smap's process.",
            "",
            "| dataset | start | start s | GN s | GN iterations | process s | smap/GTSAM process |",
            "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
            *gtsam_rows,
        ]
    if notes:
        lines += ["", "Notes:", ""] + [f"* {n}" for n in notes]
    return lines


def blas_of(executable):
    """The BLAS and LAPACK the dynamic loader resolves for an executable (ldd)."""
    try:
        out = subprocess.run(["ldd", executable], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    found = []
    for line in out.splitlines():
        if re.search(r"lib(blas|lapack|openblas|atlas|cblas)", line) and "=>" in line:
            target = line.split("=>")[1].split("(")[0].strip()
            found.append(os.path.realpath(target) if target else line.strip())
    return ", ".join(sorted(set(found))) or "none linked"


def smap_blas(executable):
    """The BLAS and LAPACK line of `smap --version` (linked in, or the shared objects bound),
    and its heap line (compare/cli/heap.h) where it has one."""
    try:
        out = subprocess.run([executable, "--version"], capture_output=True, text=True,
                             timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    blas = next((line for line in out.splitlines() if line.startswith("BLAS ")), "unknown")
    heap = next((line for line in out.splitlines() if line.startswith("heap ")), None)
    return blas + (f"; {heap}" if heap else "")


def machine_lines(command, seconds, exes, load_before):
    cpu = "unknown"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name:"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = "?"
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemTotal:"):
                mem = f"{int(line.split()[1]) / 2**20:.0f} GiB"
    load_after = " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    present = ", ".join(f"{k} `{v}`" for k, v in exes.items() if v and k != "smap")
    return [
        f"Generated by `bench/peers.py` on {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC "
        f"after {seconds:.0f} s. Command: `{command}`.",
        f"Machine: {cpu}, {os.cpu_count()} cores, {mem}, {platform.system()} {platform.release()}; load "
        f"average {load_before} before, {load_after} after (a shared machine: read absolute times "
        "as indicative, the ratios of one run as meaningful).",
        f"smap's `--version`: {smap_blas(exes['smap'])}"
        + (f"; BLAS and LAPACK g2o links (ldd): {blas_of(exes['g2o'])}" if exes.get("g2o") else "") + ".",
        f"Peers: {present or 'none found'} (docs/BENCH.md says how they were built).",
        "",
    ]


def rewrite_block(results, name, body):
    text = results.read_text(encoding="utf-8")
    pattern = re.compile(r"(<!-- bench/run:begin %s -->\n).*?(<!-- bench/run:end %s -->)" % (name, name), re.S)
    if not pattern.search(text):
        raise BenchError(f"{results} has no block '{name}' (<!-- bench/run:begin {name} --> ... end)")
    text = pattern.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(2), text, count=1)
    tmp = results.with_suffix(".md.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(results)


# --- Command line --------------------------------------------------------------------------


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="bench/peers.py",
        description="Time smap's batch optimum against the Ceres examples, g2o and GTSAM on the "
        "same g2o pose graphs, score every output with smap's objective, and write the table "
        "into bench/RESULTS.md (block 'peers').",
        epilog="Executables may also be given by environment variable: "
        + ", ".join(f"{env} ({what})" for _, env, what in EXECUTABLES.values())
        + ". An absent peer is skipped with a message.")
    for key, (option, env, what) in EXECUTABLES.items():
        p.add_argument(option, dest=key, metavar="PATH", help=f"{what} (or ${env})")
    p.add_argument("--datasets", default="all",
                   help="comma-separated names (2d/intel.g2o, intel.g2o, intel) or paths; 'all' (default): "
                   "every g2o pose graph of DATA_DIR/2d and 3d but the ground truths")
    p.add_argument("--data-dir", default=str(ROOT / "datasets" / "data"), help="default: datasets/data")
    p.add_argument("--reps", type=int, default=5, help="runs per program and dataset (default 5)")
    p.add_argument("--min-reps", type=int, default=3,
                   help="a dataset that has used its --budget stops after this many (default 3)")
    p.add_argument("--budget", type=float, default=60,
                   help="seconds per dataset after which no new repetition starts once --min-reps "
                   "are done (default 60; 0: always --min-reps, a large value: always --reps)")
    p.add_argument("--timeout", type=float, default=600, help="seconds before one run is killed (default 600)")
    p.add_argument("--out", default=str(ROOT / "build" / "bench-peers"),
                   help="folder for runs.jsonl, table.md and scratch (default build/bench-peers)")
    p.add_argument("--results", default=str(ROOT / "bench" / "RESULTS.md"),
                   help="the file whose 'peers' block is rewritten (default bench/RESULTS.md)")
    p.add_argument("--block", default="peers",
                   help="the marked block of RESULTS to rewrite (default peers; e.g. a second "
                   "block for a run on a subset of the datasets)")
    p.add_argument("--no-results", action="store_true", help="write OUT/table.md only")
    p.add_argument("--keep", action="store_true", help="keep every run's output under OUT")
    args = p.parse_args(argv)
    if args.reps < 1:
        p.error("--reps must be at least 1")
    if not 1 <= args.min_reps:
        p.error("--min-reps must be at least 1")
    args.min_reps = min(args.min_reps, args.reps)
    if args.budget < 0:
        p.error("--budget must not be negative")
    if args.timeout <= 0:
        p.error("--timeout must be positive")
    return args


def find_executables(args):
    exes = {}
    for key, (option, env, what) in EXECUTABLES.items():
        given = getattr(args, key) or os.environ.get(env)
        if key == "smap" and not given:
            given = str(ROOT / "build" / "compare" / "cli" / "smap")
        if not given:
            if key != "smap":
                note(f"{what}: not given ({option} or ${env}): skipped")
            exes[key] = None
            continue
        path = shutil.which(given) or (given if os.access(given, os.X_OK) and os.path.isfile(given) else None)
        if path is None:
            if key == "smap":
                raise BenchError(f"smap not found at {given} (build it: cmake --build build --target smap, or give --smap)")
            note(f"{what}: {given} is not an executable file: skipped")
        exes[key] = os.path.abspath(path) if path else None
    return exes


def main(argv):
    args = parse_args(argv)
    started = time.time()
    load_before = " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    try:
        exes = find_executables(args)
        data_dir = pathlib.Path(args.data_dir)
        names = default_datasets(data_dir) if args.datasets == "all" else [n for n in args.datasets.split(",") if n]
        if not names:
            raise BenchError(f"no datasets (none under {data_dir}/2d or 3d, or an empty --datasets)")
        datasets = [resolve_dataset(n, data_dir) for n in names]
        results = pathlib.Path(args.results)
        if not args.no_results and not results.is_file():
            raise BenchError(f"{results} not found (or pass --no-results)")
        out = pathlib.Path(args.out).resolve()
        args.out = str(out)  # the programs run in folders of their own: paths must be absolute
        out.mkdir(parents=True, exist_ok=True)
        records = []
        with open(out / "runs.jsonl", "w", encoding="utf-8") as runs_file:
            for name, path in datasets:
                records.append(run_dataset(args, exes, name, path, runs_file))
        command = "bench/peers.py" + "".join(f" {shlex.quote(a)}" for a in argv)
        body = "\n".join(machine_lines(command, time.time() - started, exes, load_before) + tables(records, args.reps)) + "\n"
        (out / "table.md").write_text(body, encoding="utf-8")
        if not args.no_results:
            rewrite_block(results, args.block, body)
            note(f"rewrote the '{args.block}' block of {results}")
        print(body, end="")
    except BenchError as e:
        note(str(e))
        return 2
    failed = [r for rec in records for runs in rec["runs"].values() for r in runs if r["status"] != "ok"]
    note(f"{len(records)} datasets in {time.time() - started:.0f} s; {len(failed)} failed runs; raw runs in {out / 'runs.jsonl'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
