#!/bin/sh
# Checks that every option a tool's --help lists appears in its man page as
# ".Fl <name>" (mdoc), and that the page exists.
# usage: man-options.sh BIN_DIR MAN1_DIR TOOL...
set -u
bin_dir=$1
man_dir=$2
shift 2
fail=0
for tool in "$@"; do
    page="$man_dir/$tool.1"
    if [ ! -f "$page" ]; then
        echo "FAIL: $tool has no man page $page"
        fail=1
        continue
    fi
    # Long options (--name) and short options (-x) as --help prints them.
    for opt in $("$bin_dir/$tool" --help | grep -oE '(^|[ ,])--?[A-Za-z][A-Za-z0-9-]*' | sed 's/^[ ,]*//' | sort -u); do
        name=${opt#-}
        if ! grep -Eq "(^\.Fl|[ ]Fl) \\\\?$name([ ]|$)" "$page"; then
            echo "FAIL: $tool: option $opt from --help is not in $page (.Fl $name)"
            fail=1
        fi
    done
done
[ "$fail" = 0 ] && echo "every --help option is documented"
exit $fail
