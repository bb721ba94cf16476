#!/bin/sh
# Static analysis of src/ and app/: clang-tidy (configuration: .clang-tidy) and cppcheck
# (suppressions: .cppcheck-suppressions, each with its reason), both with the compilation
# database of build/release (`cmake --preset release` writes it). `make lint` runs this.
#
#   tools/lint.sh                 every file of src/ and app/
#   tools/lint.sh src/slmsim/io   only files under the given paths
#   LINT_JOBS=2 tools/lint.sh     parallel clang-tidy processes (default: nproc)
# Exit status 1 when either tool reports a warning.
set -eu
cd "$(dirname "$0")/.."
DB=build/release/compile_commands.json
[ -f "$DB" ] || { echo "lint: $DB missing; run 'cmake --preset release' first" >&2; exit 2; }
JOBS=${LINT_JOBS:-$(nproc)}
PATHS=${*:-src app}
TIDY=$(command -v clang-tidy-14 || command -v clang-tidy)
OUT=build/lint
mkdir -p "$OUT"
status=0

files=$(find $PATHS -name '*.cpp' | sort)
echo "== clang-tidy ($TIDY) on $(echo "$files" | wc -w) files"
# The release flags come from GCC; clang-tidy ignores the GCC-only ones with this.
echo "$files" | xargs -P "$JOBS" -n 1 "$TIDY" -p build/release --quiet --extra-arg=-Wno-unknown-warning-option \
  --extra-arg=-Wno-unused-command-line-argument 2>/dev/null >"$OUT/clang-tidy.txt" || true
# Findings located in Debian's library headers (/usr/include: Eigen's dense products, toml++) are
# clang-analyzer false positives on paths through our code (e.g. "garbage value" inside Eigen's
# GEMV kernel, "leak" of an Eigen temporary); they are counted and listed in the full output but
# do not fail the lint. Everything located in src/ or app/ does.
own=$(grep -E "(warning|error):" "$OUT/clang-tidy.txt" | grep -v '^/usr/include/' | sort -u || true)
library=$(grep -E "(warning|error):" "$OUT/clang-tidy.txt" | grep -c '^/usr/include/' || true)
if [ -n "$own" ]; then
  echo "$own"
  echo "clang-tidy: $(echo "$own" | wc -l) warnings (full output: $OUT/clang-tidy.txt)"
  status=1
else
  echo "clang-tidy: clean ($library findings inside library headers, see $OUT/clang-tidy.txt)"
fi

echo "== cppcheck $(cppcheck --version | cut -d' ' -f2)"
# Only the project's own files: the database also lists the tests and benchmarks.
filter=""
for p in $PATHS; do filter="$filter --file-filter=$p/*"; done
# shellcheck disable=SC2086
cppcheck --project="$DB" $filter --enable=warning,performance,portability --inline-suppr \
  --suppressions-list=.cppcheck-suppressions --std=c++20 --library=std -j "$JOBS" --quiet \
  --error-exitcode=1 --template='{file}:{line}: {severity}: {message} [{id}]' 2>"$OUT/cppcheck.txt" || true
grep -v '^$' "$OUT/cppcheck.txt" | grep -E ': (error|warning|performance|portability|style):' | sort -u > "$OUT/cppcheck-warnings.txt" || true
if [ -s "$OUT/cppcheck-warnings.txt" ]; then
  cat "$OUT/cppcheck-warnings.txt"
  echo "cppcheck: $(wc -l < "$OUT/cppcheck-warnings.txt") warnings (full output: $OUT/cppcheck.txt)"
  status=1
else
  echo "cppcheck: clean"
fi
exit $status
