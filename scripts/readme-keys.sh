#!/usr/bin/env bash
# Rewrites the README's key table from the schema (`ftstune schema`): run it after adding
# or changing a problem-file key. Usage: bash scripts/readme-keys.sh [path/to/ftstune]
set -euo pipefail
cd "$(dirname "$0")/.."
ft="${1:-build/ftstune}"
table=$("$ft" schema)
python3 - "$table" <<'PY'
import sys
table = sys.argv[1] + "\n"
s = open("README.md").read()
begin, end = "<!-- keys:begin (ftstune schema) -->\n", "<!-- keys:end -->"
i, j = s.index(begin) + len(begin), s.index(end)
open("README.md", "w").write(s[:i] + table + s[j:])
PY
echo "README.md: key table rewritten from $ft schema"
