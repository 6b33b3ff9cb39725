# Shared by the pd-diag shell tests (source it after setting $diag): fail with a message, and
# check a command's exit status and its one line on stderr.
fail() { echo "FAIL: $*"; exit 1; }
expect_rc() {   # expect_rc RC TEXT-ON-STDERR args...
  local rc=$1 text=$2; shift 2
  local err; err=$("$diag" "$@" 2>&1 >/dev/null); local got=$?
  [[ $got -eq $rc ]] || fail "pd-diag $* exited $got, expected $rc ($err)"
  [[ $(printf '%s\n' "$err" | wc -l) -eq 1 ]] || fail "pd-diag $*: expected one line on stderr, got: $err"
  [[ $err == *"$text"* ]] || fail "pd-diag $*: stderr '$err' does not name '$text'"
}
