#!/bin/sh
# Regenerates the reference section of docs/experiments.md from the
# registry (`foresight list --markdown`). The test
# Cli.DocsReferenceMatchesTheRegistry fails when the two differ.
set -eu
cd "$(dirname "$0")/.."
BIN="${BIN:-build/foresight}"
python3 - "$BIN" <<'PY'
import subprocess, sys
doc = open("docs/experiments.md").read()
begin = "<!-- BEGIN GENERATED: foresight list --markdown -->\n"
end = "<!-- END GENERATED -->"
ref = subprocess.run([sys.argv[1], "list", "--markdown"], check=True, capture_output=True, text=True).stdout
b, e = doc.index(begin), doc.index(end)
open("docs/experiments.md", "w").write(doc[: b + len(begin)] + ref + doc[e:])
PY
