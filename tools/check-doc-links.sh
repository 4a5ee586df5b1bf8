#!/usr/bin/env bash
# Checks that every relative link in the documentation resolves: README.md,
# docs/**/*.md, scenarios/README.md, hardware/README.md, tests/fuzz/README.md.
# A link to a file must name one that exists; a link with #anchor into a
# Markdown file must name one of its headings (GitHub's slugs: lower case,
# punctuation dropped, spaces to hyphens, repeats numbered -1, -2, ...).
# Links inside fenced code blocks and to http(s)/mailto are not checked.
#
# usage: tools/check-doc-links.sh [ROOT]   (ROOT: the repository, default this one)
# Exit status 1 and one line per broken link (FILE:LINE: link: why) when any is.
set -uo pipefail
case ${1:-} in
    -h|--help) echo "usage: tools/check-doc-links.sh [ROOT]"; exit 0 ;;
    -*) echo "usage: tools/check-doc-links.sh [ROOT]" >&2; exit 2 ;;
esac
root=${1:-"$(dirname "$0")/.."}
cd "$root" || { echo "check-doc-links: no such directory: $root" >&2; exit 2; }
exec python3 - <<'PYEOF'
import os, re, sys

def docs():
    out = [p for p in ("README.md", "scenarios/README.md", "hardware/README.md",
                       "tests/fuzz/README.md") if os.path.isfile(p)]
    for top, _, files in os.walk("docs"):
        out += [os.path.join(top, f) for f in sorted(files) if f.endswith(".md")]
    return out

def lines_outside_code(path):
    fence = False
    with open(path, encoding="utf-8") as fh:
        for n, line in enumerate(fh, 1):
            if line.lstrip().startswith("```"):
                fence = not fence
                continue
            if not fence:
                yield n, line

def slug(heading):
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)   # drop punctuation (backticks, dots, parentheses, ...)
    return s.replace(" ", "-")

anchors_cache = {}
def anchors(path):
    if path not in anchors_cache:
        seen, out = {}, set()
        for _, line in lines_outside_code(path):
            m = re.match(r"#{1,6} +(.*?) *#* *$", line)
            if not m:
                continue
            base = slug(m.group(1))
            k = seen.get(base, 0)
            out.add(base if k == 0 else "%s-%d" % (base, k))
            seen[base] = k + 1
        anchors_cache[path] = out
    return anchors_cache[path]

link = re.compile(r"\]\(([^()\s]+)\)")
bad = 0
for doc in docs():
    here = os.path.dirname(doc)
    for n, line in lines_outside_code(doc):
        line = re.sub(r"`[^`]*`", "", line)   # inline code is not a link
        for target in link.findall(line):
            if re.match(r"(https?|mailto):", target):
                continue
            path, _, frag = target.partition("#")
            dest = os.path.normpath(os.path.join(here, path)) if path else doc
            why = None
            if not os.path.exists(dest):
                why = "no such file %s" % dest
            elif frag and dest.endswith(".md") and frag not in anchors(dest):
                why = "no heading #%s in %s" % (frag, dest)
            if why:
                print("%s:%d: %s: %s" % (doc, n, target, why), file=sys.stderr)
                bad += 1
sys.exit(1 if bad else 0)
PYEOF
