#!/bin/sh
# Runs one command-line case: tests/cli/<tool>/<NNNN-name>/ (see README.md).
# usage: run-case.sh CASE_DIR TOOL_BIN_DIR TEST_DATA_DIR
set -u
case_dir=$1
bin_dir=$2
data_dir=$3
shared_dir=$(cd "$(dirname "$0")/../../.." && pwd)/shared/data

if [ -f "$case_dir/requires-shared" ] && [ ! -d "$shared_dir" ]; then
    echo "skipped: needs ../shared/data"
    exit 77
fi

# Under sh -e a "! cmd" that is not the script's last command cannot fail it
# (POSIX exempts negated pipelines from -e): such a check is dead. Refuse it.
dead=$(awk '
    { line = $0; sub(/^[ \t]+/, "", line) }
    cont { cont = (line ~ /\\$/); next }
    line == "" || line ~ /^#/ { next }
    { n++; text[n] = line; at[n] = NR; cont = (line ~ /\\$/) }
    END { for (i = 1; i < n; i++) if (text[i] ~ /^! /) print at[i] }' "$case_dir/cmd")
if [ -n "$dead" ]; then
    echo "FAIL: cmd line(s) $(echo $dead) negate a command that is not the last one; under sh -e it never fails:" \
        "write 'if cmd; then exit 1; fi'"
    exit 1
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1

PATH="$bin_dir:$PATH" DATA="$data_dir" SHARED="$shared_dir" CASE="$case_dir" LC_ALL=C \
    sh -e "$case_dir/cmd" >"$work/.stdout" 2>"$work/.stderr" </dev/null
status=$?

expected_status=0
[ -f "$case_dir/exit-code" ] && expected_status=$(cat "$case_dir/exit-code")
# A case that cannot run here (it needs to mount a tmpfs, say) exits 77.
if [ "$status" = 77 ] && [ "$expected_status" != 77 ]; then
    head -n 3 "$work/.stderr"
    exit 77
fi

fail=0
if [ "$status" != "$expected_status" ]; then
    echo "FAIL: exit status $status, expected $expected_status"
    fail=1
fi
if [ -f "$case_dir/expected-stdout" ] && ! cmp -s "$case_dir/expected-stdout" "$work/.stdout"; then
    echo "FAIL: stdout differs from expected-stdout:"
    diff "$case_dir/expected-stdout" "$work/.stdout" | head -40
    fail=1
fi
if [ -f "$case_dir/expected-stderr" ]; then
    # Each line of expected-stderr is an extended regular expression that must match a line of stderr.
    while IFS= read -r pattern; do
        [ -n "$pattern" ] || continue
        if ! grep -Eq -- "$pattern" "$work/.stderr"; then
            echo "FAIL: stderr has no line matching: $pattern"
            fail=1
        fi
    done <"$case_dir/expected-stderr"
fi
if [ "$expected_status" != 0 ] && [ "$(wc -l <"$work/.stderr")" -lt 1 ]; then
    echo "FAIL: a failing command must say why on stderr"
    fail=1
fi
if [ "$fail" != 0 ]; then
    echo "--- stderr ---"
    head -40 "$work/.stderr"
fi
exit $fail
