#!/bin/sh
# Mutation check: applies each named mutation of tests/mutations/mutations.txt to a scratch
# copy of the sources, rebuilds incrementally, runs a subset of the tests, and prints which
# tests went red. Exits 1 if any mutation survives (or no longer applies, or does not build).
#   tools/mutants.sh [--tests REGEX] [--only NAME-REGEX] [--scratch DIR] [--list FILE] [--jobs N]
# The scratch copy and its build directory are made once and reused between runs.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
scratch=${TMPDIR:-/tmp}/ppmcl-mutants-$(id -u)
list=$root/tests/mutations/mutations.txt
only=.
jobs=1
# A subset that runs in a few minutes and between them sees every mutation in the list.
tests='GlassBall\.|GlassPlane|Mirror\.|Pbrt|PerPhotonRace|LongRunBatch|Scale\.|FloorUnderPointLight|TreeQuery|GuidedEmission|GuidedBounce|NoSelfIntersection|EveryAlpha'
while [ $# -gt 0 ]; do
    case $1 in
        --tests) tests=$2; shift 2 ;;
        --only) only=$2; shift 2 ;;
        --scratch) scratch=$2; shift 2 ;;
        --list) list=$2; shift 2 ;;
        --jobs) jobs=$2; shift 2 ;;
        *) echo "tools/mutants.sh: unknown argument '$1' (expected --tests, --only, --scratch, --list or --jobs)" >&2; exit 2 ;;
    esac
done
[ -f "$list" ] || { echo "tools/mutants.sh: no mutation list at $list" >&2; exit 2; }
source=$scratch/src build=$scratch/build log=$scratch/log
# The pbrt references lie beside the tree (../shared/refs), not beside the scratch copy.
export PPMCL_REFERENCE_DIR=${PPMCL_REFERENCE_DIR:-$root/../shared/refs}
mkdir -p "$source" "$log"
# Refresh the copy from the working tree (tracked and untracked, not ignored files): only files
# whose text differs are copied, and get the copy's time, so the rebuild stays incremental
# and sees them.
(cd "$root" && git ls-files -co --exclude-standard) | while IFS= read -r file; do
    if [ -f "$root/$file" ] && ! cmp -s "$root/$file" "$source/$file"; then
        mkdir -p "$source/$(dirname "$file")"
        cp "$root/$file" "$source/$file"
    fi
done
if [ ! -f "$build/CMakeCache.txt" ]; then
    cmake -S "$source" -B "$build" -DCMAKE_BUILD_TYPE=Release > "$log/configure.txt" 2>&1 ||
        { echo "configure failed: $log/configure.txt" >&2; exit 2; }
fi

# mutate NAME apply|revert: edits the scratch copy; prints "ok" or why it did not apply.
mutate() {
    python3 - "$list" "$source" "$1" "$2" <<'PY'
import os, sys
listing, source, wanted, action = sys.argv[1:]
edits, name = [], None
for line in open(listing):
    line = line.rstrip("\n")
    if line.startswith("== "):
        name = line[3:].split(":", 1)[0].strip()
    elif name == wanted and line.startswith(("file: ", "find: ", "replace: ")):
        key, value = line.split(": ", 1)
        if key == "file": edits.append({"file": value})
        else: edits[-1][key] = value
for edit in edits:
    path = os.path.join(source, edit["file"])
    pristine = path + ".pristine"
    if action == "revert":
        if os.path.exists(pristine):
            os.replace(pristine, path)
            os.utime(path, None)  # newer than what the mutant built, so make rebuilds it
        continue
    text = open(pristine if os.path.exists(pristine) else path).read()
    if text.count(edit["find"]) != 1:
        print("did not apply: %s holds the text %d times: %s" % (edit["file"], text.count(edit["find"]), edit["find"]))
        sys.exit(0)
if action == "apply":
    # Edits of one file apply in order to the same text, each to the pristine file's words.
    mutated = {}
    for edit in edits:
        path = os.path.join(source, edit["file"])
        pristine = path + ".pristine"
        if not os.path.exists(pristine): os.replace(path, pristine)
        text = mutated.get(path, open(pristine).read())
        if text.count(edit["find"]) != 1:
            print("did not apply: %s holds the text %d times after the edits before it: %s" % (edit["file"], text.count(edit["find"]), edit["find"]))
            for done in mutated: os.replace(done + ".pristine", done)
            sys.exit(0)
        mutated[path] = text.replace(edit["find"], edit["replace"])
    for path, text in mutated.items():
        open(path, "w").write(text)
    print("ok")
PY
}

names=$(sed -n 's/^== \([^:]*\):.*/\1/p' "$list" | grep -E -- "$only" || true)
[ -n "$names" ] || { echo "tools/mutants.sh: no mutation matches '$only'" >&2; exit 2; }
for name in $names; do mutate "$name" revert; done # an interrupted earlier run

# The "tests: REGEX" line of mutation NAME, if any: tests added to the subset for it.
extra_tests() {
    awk -v wanted="$1" '/^== /{split(substr($0, 4), part, ":"); name = part[1]} name == wanted && /^tests: /{print substr($0, 8)}' "$list"
}

run_tests() { # $1: log name, $2: extra tests; prints the failing tests' names, one a line
    local pattern=$tests
    [ -n "${2:-}" ] && pattern="$tests|$2"
    ctest --test-dir "$build" -R "$pattern" -j"$jobs" --timeout 600 > "$log/$1.txt" 2>&1 || true
    sed -n 's/^[[:space:]]*[0-9]* - \(.*\) (\(Failed\|Timeout\|SEGFAULT\|Subprocess aborted\|Exception\|Not Run\).*/\1/p' "$log/$1.txt"
}

echo "building the unmutated copy in $build"
cmake --build "$build" -j"$jobs" > "$log/build-baseline.txt" 2>&1 || { echo "the unmutated copy does not build: $log/build-baseline.txt" >&2; exit 2; }
baseline=$(run_tests baseline)
if [ -n "$baseline" ]; then
    echo "tests red before any mutation (fix them first; see $log/baseline.txt):"
    echo "$baseline" | sed 's/^/    /'
    exit 2
fi
selected=$(sed -n 's/^100% tests passed, 0 tests failed out of \([0-9]*\)/\1/p' "$log/baseline.txt")
echo "tests run per mutation: $selected (ctest -R '$tests')"

survivors=0
printf '%-40s %s\n' MUTATION RESULT
for name in $names; do
    status=$(mutate "$name" apply)
    if [ "$status" != ok ]; then
        printf '%-40s %s\n' "$name" "$status"
        survivors=$((survivors + 1))
        continue
    fi
    if ! cmake --build "$build" -j"$jobs" > "$log/build-$name.txt" 2>&1; then
        printf '%-40s %s\n' "$name" "did not build: $log/build-$name.txt"
        survivors=$((survivors + 1))
    else
        red=$(run_tests "$name" "$(extra_tests "$name")" | tr '\n' ' ')
        if [ -n "$red" ]; then
            printf '%-40s killed by: %s\n' "$name" "$red"
        else
            printf '%-40s SURVIVED\n' "$name"
            survivors=$((survivors + 1))
        fi
    fi
    mutate "$name" revert > /dev/null
done
cmake --build "$build" -j"$jobs" > "$log/build-restored.txt" 2>&1 || true
echo "$survivors mutation(s) not killed; logs in $log"
[ "$survivors" -eq 0 ]
