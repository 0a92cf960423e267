#!/usr/bin/env python3
"""Docs check: run every command the documentation shows, so the docs cannot drift from the code.

    docs_check.py --lfdem BUILD/lfdem [--source SRC] [--keep DIR] [--list]

Two kinds of command are checked in README.md, docs/*.md and docs/examples/README.md:

* **Fenced ```sh blocks are run as written**, in order, in a scratch folder per document laid out like the
  repository (build -> the build tree of the binary under test; scenes/, analysis/, scripts/ -> the
  sources; docs/examples/*.toml copied, because a sweep writes beside its file). Each block runs
  in `bash -eo pipefail` in a plain environment (PATH=/usr/bin:/bin, no OMP_* variables), must
  exit 0, and every file or folder it names with `-o` must exist afterwards. Only the
  substitutions in TINY are applied first: they shorten runs (fewer particles, less strain) and
  never change a command's options. Each one must still match its document, so the table
  cannot go stale unnoticed; SKIP lists commands not run here, each with its reason.
* **Every other command line** (indented blocks, other fences, inline `code` spans) that calls
  `lfdem`/`build/lfdem`, `analysis/*.py` or `scripts/*` is checked statically: the program or
  script exists, and every `--option` it uses appears in that (sub)command's `--help`.

Exit status 0 when everything passed; the failures are listed with document and line.
"""
import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

DOCS = ["README.md", "docs/figures.md", "docs/examples/README.md", "docs/interfaces.md", "docs/geometry.md",
        "docs/lfdem-comparison.md", "docs/rigidity-format.md", "docs/stiff-cases.md", "docs/physics.md"]

# (document, text in the document or in a file it uses, replacement, reason)
TINY = [
    ("docs/examples/sweep-small.toml", "strain = 0.3", "strain = 0.12",
     "the small sweep to strain 0.12 instead of 0.3 (12 points, ~1 min instead of 3)"),
    ("docs/examples/sweep-small.toml", "from_strain = 0.1", "from_strain = 0.04",
     "window from 0.04 so that the shortened runs keep frames to analyse"),
    ("docs/examples/README.md", "--set run.strain=0.8 --set output.frame_every=0.02 -o run.h5",
     "--set run.strain=0.4 --set output.frame_every=0.02 -o run.h5", "the example run to strain 0.4"),
    ("docs/examples/README.md", "--set system.phi=0.78 --set run.strain=0.2",
     "--set system.phi=0.78 --set system.N=200 --set run.strain=0.2",
     "the N = 2000 snapshot example with N = 200 (minutes -> seconds)"),
]
# (document, command prefix, reason): commands of ```sh blocks that are not run here
SKIP = [
    ("docs/figures.md", "/usr/bin/python3 analysis/plot_selftest.py ",
     "the plot self-test is its own ctest (plot_selftest), run with these arguments"),
]

PROGRAM_RE = re.compile(r"(?:^|[\s`(])((?:build/)?lfdem|analysis/[\w.-]+\.py|scripts/[\w.-]+\.sh)(?=\s|$|`)")


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def blocks(text):
    """Yield (kind, first_line, text): kind 'sh' (fenced sh), 'code' (other fences, indented)."""
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        m = re.match(r"^```(\w*)", lines[i])
        if m:
            lang, start, body = m.group(1), i + 2, []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            yield ("sh" if lang in ("sh", "bash") else "code", start, "\n".join(body))
            i += 1
            continue
        if lines[i].startswith("    ") and (i == 0 or not lines[i - 1].strip()):
            start, body = i + 1, []
            while i < len(lines) and (lines[i].startswith("    ") or not lines[i].strip()):
                body.append(lines[i][4:])
                i += 1
            yield ("code", start, "\n".join(body).rstrip())
            continue
        i += 1


def inline_spans(text):
    for n, line in enumerate(text.split("\n"), 1):
        for m in re.finditer(r"`([^`]+)`", line):
            yield n, m.group(1)


def joined_commands(block):
    """Split a shell block into commands (continuation lines joined, comments dropped)."""
    out, cur, first, ln = [], "", 0, 0
    for ln, raw in enumerate(block.split("\n")):
        line = raw.rstrip()
        if not cur:
            first = ln
        if line.endswith("\\"):
            cur += line[:-1] + " "
            continue
        cur += line
        s = cur.strip()
        if s and not s.startswith("#"):
            out.append((first, s))
        cur = ""
    return out


class Check:
    def __init__(self, a):
        self.a = a
        self.src = os.path.abspath(a.source)
        self.lfdem = os.path.abspath(a.lfdem)
        self.fail = []
        self.help_cache = {}
        self.n_run = self.n_static = 0
        self.used_tiny = set()
        self.used_skip = set()

    def err(self, where, msg):
        self.fail.append(f"{where}: {msg}")
        print(f"FAIL {where}: {msg}", flush=True)

    # ---- static checks -------------------------------------------------------------------
    def help_text(self, prog, sub):
        key = (prog, tuple(sub))
        if key not in self.help_cache:
            if prog == "lfdem":
                cmd = [self.lfdem] + sub + ["--help"]
            else:
                cmd = ["/usr/bin/python3", os.path.join(self.src, prog), "--help"]
            try:
                p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=self.env(self.src))
                self.help_cache[key] = p.stdout + p.stderr
            except (OSError, subprocess.TimeoutExpired) as e:
                self.help_cache[key] = f"<{e}>"
        return self.help_cache[key]

    def static(self, where, cmdline):
        try:
            toks = shlex.split(cmdline, comments=True)
        except ValueError:
            toks = cmdline.split()
        for k, t in enumerate(toks):
            m = PROGRAM_RE.fullmatch(t) if t else None
            if not m or (k > 0 and toks[k - 1].startswith("--")):  # an option's value (--lfdem build/lfdem)
                continue
            prog = "lfdem" if t in ("lfdem", "build/lfdem") else t
            rest = toks[k + 1:]
            end = next((j for j, r in enumerate(rest) if r in ("|", "&&", ";", "||", ">", "2>")), len(rest))
            rest = rest[:end]
            if prog != "lfdem":
                if not os.path.exists(os.path.join(self.src, prog)):
                    self.err(where, f"`{prog}` does not exist in the repository")
                    continue
                if not prog.endswith(".py"):
                    continue
                sub = []
            else:
                sub = []
                if rest and re.fullmatch(r"[a-z]+", rest[0]):
                    sub = [rest[0]]
                    if rest[0] == "sweep" and len(rest) > 1 and rest[1] == "collect":
                        sub.append("collect")
            opts = {r.split("=", 1)[0] for r in rest if re.fullmatch(r"--[a-z][\w-]*(=.*)?", r)}
            if not opts and not sub:
                continue
            self.n_static += 1
            h = self.help_text(prog, sub)
            if prog == "lfdem" and sub and ("unknown command" in h.lower() or "unknown subcommand" in h.lower()):
                self.err(where, f"`lfdem {' '.join(sub)}`: not a command ({h.strip()[:120]})")
                continue
            for o in sorted(opts):
                if o != "--help" and not re.search(re.escape(o) + r"(?![\w-])", h):
                    self.err(where, f"`{prog} {' '.join(sub)}` has no option {o} in its --help")

    # ---- running -------------------------------------------------------------------------
    def env(self, cwd):
        return {"PATH": "/usr/bin:/bin", "HOME": cwd, "LANG": "C.UTF-8", "MPLBACKEND": "Agg"}

    def tiny(self, doc, text):
        for d, old, new, _ in TINY:
            if d == doc and old in text:
                text = text.replace(old, new)
                self.used_tiny.add((d, old))
        return text

    def workdir(self, w):
        os.makedirs(w)
        os.symlink(os.path.dirname(self.lfdem), os.path.join(w, "build"))  # the build tree (cmake --install)
        for d in ("scenes", "analysis", "scripts", "tests"):
            os.symlink(os.path.join(self.src, d), os.path.join(w, d))
        ex = os.path.join(w, "docs", "examples")
        os.makedirs(ex)
        for f in sorted(os.listdir(os.path.join(self.src, "docs", "examples"))):
            if f.endswith(".toml"):
                rel = "docs/examples/" + f
                with open(os.path.join(ex, f), "w", encoding="utf-8") as o:
                    o.write(self.tiny(rel, read(os.path.join(self.src, rel))))

    def run_block(self, w, where, doc, block):
        keep = []
        for off, cmd in joined_commands(block):
            self.static(f"{where}+{off}", cmd)
            skip = next((r for d, pre, r in SKIP if d == doc and cmd.startswith(pre)), None)
            if skip:
                print(f"skip {where}+{off}: {cmd[:60]}... ({skip})", flush=True)
                self.used_skip.add((doc, next(pre for d, pre, _ in SKIP if d == doc and cmd.startswith(pre))))
            else:
                keep.append(cmd)
        if not keep:
            return
        script = self.tiny(doc, "\n".join(keep))
        t0 = time.time()
        p = subprocess.run(["bash", "-eo", "pipefail", "-c", script], cwd=w, env=self.env(w), capture_output=True,
                           text=True, timeout=self.a.timeout)
        self.n_run += 1
        dt = time.time() - t0
        if p.returncode != 0:
            tail = (p.stdout + p.stderr).strip().split("\n")[-12:]
            self.err(where, f"block exited with {p.returncode} after {dt:.0f} s:\n    " + "\n    ".join(tail))
            return
        for _, cmd in joined_commands(script):
            toks = shlex.split(cmd, comments=True)
            for k, t in enumerate(toks[:-1]):
                if t in ("-o", "--output") and not os.path.exists(os.path.join(w, toks[k + 1])):
                    self.err(where, f"`{cmd[:60]}...` exited 0 but wrote no {toks[k + 1]}")
        print(f"ok   {where}: {len(keep)} commands in {dt:.0f} s", flush=True)

    def main(self):
        top = self.a.keep or tempfile.mkdtemp(prefix="lfdem_docs_")
        if self.a.keep:
            shutil.rmtree(top, ignore_errors=True)
            os.makedirs(top)
        for doc in DOCS:
            path = os.path.join(self.src, doc)
            if not os.path.exists(path):
                continue
            text = read(path)
            w = os.path.join(top, doc.replace("/", "_"))  # one repository-like folder per document
            self.workdir(w)
            for kind, line, body in blocks(text):
                where = f"{doc}:{line}"
                if kind == "sh":
                    if self.a.list:
                        print(f"run  {where}:\n  " + "\n  ".join(c for _, c in joined_commands(self.tiny(doc, body))))
                        continue
                    self.run_block(w, where, doc, body)
                else:
                    for off, cmd in joined_commands(body):
                        self.static(f"{where}+{off}", cmd)
            for n, span in inline_spans(text):
                if PROGRAM_RE.search(" " + span):
                    self.static(f"{doc}:{n}", span)
        for d, old, _, why in TINY:
            if (d, old) not in self.used_tiny and not self.a.list:
                self.err(d, f"stale TINY substitution (text not found): {old!r} ({why})")
        for d, pre, why in SKIP:
            if (d, pre) not in self.used_skip and not self.a.list:
                self.err(d, f"stale SKIP entry (no command starts with it): {pre!r} ({why})")
        if not self.a.keep:
            shutil.rmtree(top, ignore_errors=True)
        print(f"docs check: {self.n_run} blocks run, {self.n_static} command lines checked against --help, "
              f"{len(self.fail)} failures")
        return 1 if self.fail else 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--lfdem", required=True, help="the lfdem binary under test")
    p.add_argument("--source", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."),
                   help="repository root (default: this file's ..)")
    p.add_argument("--keep", help="scratch folder to use and keep (default: a temporary one, removed)")
    p.add_argument("--timeout", type=float, default=600, help="seconds per block (default 600)")
    p.add_argument("--list", action="store_true", help="only list the commands that would run")
    return Check(p.parse_args()).main()


if __name__ == "__main__":
    sys.exit(main())
