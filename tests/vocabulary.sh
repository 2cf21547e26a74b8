#!/bin/sh
# One name, one unit and one default per quantity across the tools
# (auvsurvey(7), "Units and defaults"), read from every tool's --help:
#   1. an option of one name means one quantity: wherever it appears it has
#      the same type, valid range, default and unit word, but for the names
#      listed in $different (each a different quantity in different tools);
#   2. no option takes radians: angles on the command line are degrees;
#   3. the old names of a quantity are not offered (they are hidden aliases);
#   4. quantities under different names, or whose default --help states in
#      words, have one default: the pairs in $same.
# usage: vocabulary.sh BIN_DIR TOOL...
set -u
bin_dir=$1
shift
fail=0
table=$(mktemp)
trap 'rm -f "$table"' EXIT

# One record an option: tool|names|spec (type, range, default)|default|description.
for tool in "$@"; do
    "$bin_dir/$tool" --help | awk -v tool="$tool" '
        function flush() {
            if (names != "") printf "%s|%s|%s|%s|%s\n", tool, names, spec, dflt, desc
            names = ""
        }
        /^  -/ {
            flush()
            line = $0; sub(/^  /, "", line)
            split(line, w, " "); names = w[1]
            rest = substr(line, length(names) + 2)
            # The spec runs to the first two spaces; the description follows.
            cut = index(rest, "  ")
            if (cut) { spec = substr(rest, 1, cut - 1); desc = substr(rest, cut); sub(/^ +/, "", desc) }
            else { spec = rest; desc = "" }
            sub(/ REQUIRED.*$/, "", spec); sub(/ Excludes:.*$/, "", spec); sub(/ Needs:.*$/, "", spec)
            dflt = ""
            if (match(spec, /=[^ ]*$/)) dflt = substr(spec, RSTART + 1)
            next
        }
        names != "" && /^                    / { d = $0; sub(/^ +/, "", d); desc = desc (desc == "" ? "" : " ") d; next }
        { flush() }
        END { flush() }'
done > "$table"

[ -s "$table" ] || { echo "FAIL: no options read from --help"; exit 1; }

# Every long name of a record, one a line: tool|--name|spec|default|unit.
# The unit is the first unit word of the description.
longs=$(awk -F'|' '{
    n = split($2, names, ",")
    unit = ""
    d = tolower($5)
    if (match(d, /(degrees|radians|metres|pixels|seconds|per second|percent)/)) unit = substr(d, RSTART, RLENGTH)
    for (i = 1; i <= n; i++) if (names[i] ~ /^--/) printf "%s|%s|%s|%s|%s\n", $1, names[i], $3, $4, unit
}' "$table")

# 1. A name wherever it appears: one default and one unit word; for the
# quantities of the shared option adders (cli/tool.hpp) one type and range too.
# Names that mean a different quantity in each tool, and why:
#   --output --metrics-out --area --layer --range --path --poses --resolution --cell --origin --method
#       each tool's own input, output, grid or choice, described in its page
#   --turn-radius plan-path's serves the sonar pass's patterns and the camera
#                 pass's methods (0: the grid path's corners); pairs below
#   --altitude    the sonar's in sonar2oct, the camera's elsewhere (pairs below)
#   --max-range   a sensor model's ray, the gain's rays, the fast camera's points
#   --p-hit --p-miss   the camera's and the sonar's sensor models
#   --stride      a gain map's rays at half resolution (oct-infogain), every 8th
#                 pixel for the planners' ranking
#   --voxel --supersede --outlier-neighbours --uniqueness --speckle-window
#   --speckle-range --pixel-step   the single tool's stock setting, and survey's
#                 tuned loop (survey(1) says why each differs)
different=" --help --version --output --metrics-out --area --layer --range --path --poses --resolution --cell --origin"
different="$different --method --turn-radius --altitude --max-range --p-hit --p-miss --stride --voxel --supersede"
different="$different --outlier-neighbours --uniqueness --speckle-window --speckle-range --pixel-step "
ranged=" --width --height --hfov --baseline --rugosity-window --top --score-top --recon --ping-rate --start "
echo "$longs" | awk -F'|' -v different="$different" -v ranged="$ranged" '
    index(different, " " $2 " ") { next }
    {
        key = $2
        s = $3
        if (!index(ranged, " " key " ")) s = ""
        if (!(key in tool)) { tool[key] = $1; spec[key] = s; dflt[key] = $4; unit[key] = $5; next }
        if (s != spec[key] || $4 != dflt[key] || $5 != unit[key]) {
            printf "FAIL: %s: %s has \"%s\" default \"%s\" (%s), %s has \"%s\" default \"%s\" (%s)\n", key,
                tool[key], spec[key], dflt[key], unit[key], $1, s, $4, $5
            bad = 1
        }
    }
    END { exit bad }' || fail=1

# 2. Angles on the command line are degrees.
if awk -F'|' '$5 ~ /radian/ { printf "FAIL: %s %s takes radians: %s\n", $1, $2, $5; bad = 1 } END { exit !bad }' "$table"
then fail=1; fi

# 3. Old names, kept as hidden aliases that warn.
for old in "mesh-eval --method" "mesh-eval --top" "oct-rugosity --window" "survey --start-yaw"; do
    tool=${old%% *} name=${old#* }
    if echo "$longs" | grep -q "^$tool|$name|"; then
        echo "FAIL: $tool --help offers $name, the old name of a quantity"
        fail=1
    fi
done

# 4. One default under two names, or stated in words.
value() {  # TOOL NAME [REGEX]: the default --help shows (=X), or the first number REGEX finds in the description.
    awk -F'|' -v tool="$1" -v name="$2" -v re="${3:-}" '
        $1 == tool && ("," $2 ",") ~ ("," name ",") {
            if (re == "") { print $4; exit }
            if (match($5, re)) { s = substr($5, RSTART, RLENGTH); gsub(/[^0-9.]/, "", s); print s; exit }
        }' "$table"
}
same() {  # QUANTITY then pairs of "TOOL NAME [REGEX]" words joined by ':'
    quantity=$1
    shift
    want=
    for spec in "$@"; do
        t=$(echo "$spec" | cut -d: -f1) n=$(echo "$spec" | cut -d: -f2) r=$(echo "$spec" | cut -d: -f3-)
        got=$(value "$t" "$n" "$r")
        if [ -z "$got" ]; then echo "FAIL: $quantity: no default for $t $n in its --help"; fail=1; continue; fi
        if [ -z "$want" ]; then want=$got first="$t $n"; continue; fi
        if [ "$got" != "$want" ]; then
            echo "FAIL: $quantity: $first defaults to $want, $t $n to $got"
            fail=1
        fi
    done
}
same "start heading" "plan-path:--start:default [0-9.]+" "survey:--start:default [0-9.]+"
same "sonar pass turning radius" "survey:--sonar-turn-radius" "plan-path:--turn-radius:default [0-9.]+ for patterns"
same "camera pass turning radius" "survey:--turn-radius" "plan-path:--turn-radius:[0-9.]+ for methods"
same "sonar altitude" "survey:--sonar-altitude" "sonar2oct:--altitude" "plan-path:--altitude:--z .default [0-9.]+"
same "camera altitude" "survey:--altitude" "cam-sim:--altitude" "oct-infogain:--altitude" \
    "plan-path:--altitude:surface .default [0-9.]+"
same "sonar swath" "sonar2oct:--swath" "plan-path:--swath"
same "ping rate" "sonar2oct:--ping-rate" "survey:--ping-rate"
same "rugosity window" "oct-rugosity:--rugosity-window" "plan-path:--rugosity-window" "survey:--rugosity-window"
same "top surface" "oct-rugosity:--top" "plan-path:--top" "survey:--top" "survey:--score-top" "mesh-eval:--score-top"
same "field of view" "survey:--hfov" "cam-sim:--hfov" "plan-path:--hfov" "oct-infogain:--hfov"

[ "$fail" = 0 ] && echo "one name, one unit and one default a quantity across $# tools"
exit $fail
