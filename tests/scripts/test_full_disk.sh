#!/bin/sh
# A disk that cannot hold the run's file (the file-size limit, ulimit -f, standing in for a full
# disk): jamlines-produce stops with one line naming the file and a non-zero exit, and leaves a
# file that jamlines still reads. Usage: test_full_disk.sh BIN_DIR
BIN=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
(ulimit -f 300; exec "$BIN/jamlines-produce" --n 500 --delta 0.41 --xs 0.3 --time-scale 0.01 -o "$T/run.h5" --quiet) \
  2>"$T/err"
rc=$?
fail=0
[ "$rc" -ne 0 ] || { echo "FAIL: exit status 0 on a file that cannot fit"; fail=1; }
[ "$(wc -l <"$T/err")" -eq 1 ] || { echo "FAIL: not one line on stderr:"; cat "$T/err"; fail=1; }
grep -q "$T/run.h5" "$T/err" || { echo "FAIL: the error does not name the file: $(cat "$T/err")"; fail=1; }
"$BIN/jamlines" info "$T/run.h5" >"$T/info" 2>&1 || { echo "FAIL: the file left behind does not read:"; cat "$T/info"; fail=1; }
[ "$fail" -eq 0 ] && echo "test_full_disk: ok ($(cat "$T/err"))"
exit "$fail"
