#!/usr/bin/env python3
"""Runs the code of docs/analysis.md: its ```sh blocks (with build/foresight
replaced by the foresight under test, experiments/ paths by the source
tree's) and its ```python blocks, in order, in one fresh directory; every
assert in them must hold, and the files they write must exist.

usage: analysis_doc.py SOURCE_DIR FORESIGHT WORK_DIR
Exit 77 (ctest's skip) only when python3-pandas is missing."""
import os
import re
import shutil
import subprocess
import sys

source, foresight, work = sys.argv[1:4]
try:
    import pandas  # noqa: F401
except ImportError as e:
    print(f"SKIP: python3-pandas is not installed (apt-get install python3-pandas python3-matplotlib; "
          f"tests/packages.txt): {e}")
    sys.exit(77)

shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
os.chdir(work)
text = open(os.path.join(source, "docs", "analysis.md"), encoding="utf-8").read()
blocks = re.findall(r"^```(sh|python)\n(.*?)^```", text, flags=re.S | re.M)
assert any(k == "python" for k, _ in blocks), "docs/analysis.md has no python block"
scope = {}
for kind, code in blocks:
    if kind == "sh":
        code = code.replace("build/foresight", foresight).replace("experiments/", os.path.join(source, "experiments") + "/")
        print("$", code.strip())
        subprocess.run(["sh", "-e", "-c", code], check=True)
    else:
        print(">>>", code.strip().splitlines()[0], "...")
        exec(compile(code, "docs/analysis.md", "exec"), scope)

for f in ["trials.csv", "calls.csv", "failure_rate.pdf", "calls_ecdf.png", "ecdf.pdf", "reasons.png"]:
    assert os.path.getsize(f) > 0, f
# The typed columns, once more, independently of the page's own asserts.
t = pandas.read_csv("trials.csv")
assert t["count"].dtype.kind == "i", t.dtypes
assert t["path_length"].dtype.kind == "f"
assert t["seed"].dtype.kind in "iu"
assert set(t["estimator"]) == {"last_observation", "ukf"}, set(t["estimator"])
print("ok:", len(t), "trial rows,", len(pandas.read_csv("calls.csv")), "calls")
