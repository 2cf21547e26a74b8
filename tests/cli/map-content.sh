# Sourced by the cases that compare maps made by different command lines
# (another input name, -j, a resumed run): cmp_map [-s] A B compares their
# content, leaving out the header comments that record how each was made
# (# auvsurvey version / command, before the "data" line).
cmp_map() {
    cmp_map_s=
    if [ "$1" = -s ]; then cmp_map_s=-s; shift; fi
    for cmp_map_f in "$1" "$2"; do
        sed '/^data$/,$!{/^# auvsurvey \(version\|command\) /d}' "$cmp_map_f" > "$cmp_map_f.content"
    done
    cmp $cmp_map_s "$1.content" "$2.content"
}
