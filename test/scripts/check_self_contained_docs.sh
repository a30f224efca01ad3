#!/usr/bin/env bash
# Fails when a file of the package cites what a reader of the repository cannot follow: a
# design document outside it ("DESIGN.md", "../shared/") or a tracker's issue number
# ("issue 4", "Issue #12"). What a reader needs is in docs/.
# Usage: check_self_contained_docs.sh <package_dir> <junit_xml_out>
set -u
pkg=$1; out=$2
mkdir -p "$(dirname "$out")"
self=test/scripts/check_self_contained_docs.sh
cd "$pkg" || exit 2
# The package's own files: git's list when it is a clone, else every file but the build trees.
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files=$(git ls-files | grep -vxF "$self")
else
  files=$(find . -type f -not -path './build/*' -not -path './install/*' -not -path './log/*' \
          -not -path './out/*' -not -path './.git/*' | sed 's|^\./||' | grep -vxF "$self")
fi
pattern='DESIGN\.md|\.\./shared/|[Ii]ssue #?[0-9]+'
hits=$(printf '%s\n' "$files" | grep -vE '\.(png|bag|jpg)$' | tr '\n' '\0' | xargs -0 grep -nIE "$pattern" 2>/dev/null || true)
n=$(printf '%s\n' "$files" | wc -l)
esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g'; }
if [ -n "$hits" ]; then
  msg=$(printf '%s' "$hits" | esc)
  printf '<?xml version="1.0"?>\n<testsuite name="self_contained_docs" tests="1" failures="1" errors="0"><testcase classname="self_contained_docs" name="no_citation_outside_the_repository"><failure message="citations a reader cannot follow">%s</failure></testcase></testsuite>\n' "$msg" > "$out"
  echo "files cite what is not in the repository (a design document outside it, or an issue number):"
  echo "$hits"
  exit 1
fi
printf '<?xml version="1.0"?>\n<testsuite name="self_contained_docs" tests="1" failures="0" errors="0"><testcase classname="self_contained_docs" name="no_citation_outside_the_repository"/></testsuite>\n' > "$out"
echo "no citation outside the repository ($n files checked)"
