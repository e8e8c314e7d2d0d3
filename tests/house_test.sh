#!/usr/bin/env bash
# The house's own facts, checked from the source so that they cannot drift (issue 27): every end-to-end section is a
# CTest entry, and the counts and lists the docs state are the tree's. Usage: tests/house_test.sh [PATH_TO_P4D]
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/tests/lib.sh"
python=/usr/bin/python3

# ---- every `section NAME` of tests/*_test.sh is registered in tests/CMakeLists.txt, and nothing else is ----
section sections
check "every section of the end-to-end scripts is a CTest entry (tests/CMakeLists.txt's P4D_END_TO_END) and every entry a section" \
  "$python" - "$root/tests" <<'PY'
import pathlib, re, sys
tests = pathlib.Path(sys.argv[1])
cmake = (tests / "CMakeLists.txt").read_text()
block = cmake[cmake.index("set(P4D_END_TO_END"):]
block = block[:block.index(")")]
registered = set()
for entry in block.split()[1:]:
    script, _, sections = entry.partition(":")
    registered.add((script, sections.split("+")[0]))
present = set()
for path in sorted(tests.glob("*_test.sh")):
    for name in re.findall(r"^section ([A-Za-z0-9_]+)\s*$", path.read_text(), re.M):
        present.add((path.name[:-len("_test.sh")], name))
missing = sorted(present - registered)
stale = sorted(registered - present)
assert not missing, "sections never run (add them to P4D_END_TO_END): %s" % missing
assert not stale, "registered entries with no section: %s" % stale
PY

# ---- the counts and lists the docs state ----
section facts
check "docs/architecture.md states the bad-input matrix's number of cases as tests/bad_input_test.sh has them" \
  "$python" - "$root" <<'PY'
import pathlib, re, sys
root = pathlib.Path(sys.argv[1])
cases = len(re.findall(r"^section ", (root / "tests/bad_input_test.sh").read_text(), re.M))
for doc in ("docs/architecture.md", "README.md", "docs/reliability.md"):
    for stated in re.findall(r"(\d+)[ -](?:case|section)s?\b[^.]*?bad-input|bad-input matrix \((\d+)", (root / doc).read_text()):
        n = int(next(x for x in stated if x))
        assert n == cases, "%s says %d bad-input cases, tests/bad_input_test.sh has %d" % (doc, n, cases)
PY
check "docs/architecture.md names every test script of tests/" "$python" - "$root" <<'PY'
import pathlib, sys
root = pathlib.Path(sys.argv[1])
text = (root / "docs/architecture.md").read_text()
unnamed = [p.name for p in sorted((root / "tests").glob("*_test.sh")) if p.name not in text]
assert not unnamed, "docs/architecture.md does not name %s" % unnamed
PY
check "geometry/episode.h's count of episode layouts matches the layouts it lists" "$python" - "$root" <<'PY'
import pathlib, re, sys
text = (pathlib.Path(sys.argv[1]) / "geometry/episode.h").read_text()
head = text[:text.index("#pragma once")]
words = {"Two": 2, "Three": 3, "Four": 4, "Five": 5, "Six": 6}
stated = re.search(r"// (\w+) layouts are read", head).group(1)
listed = len(re.findall(r"^//  - ", head, re.M))
assert words[stated] == listed, (stated, listed)
PY

finish
