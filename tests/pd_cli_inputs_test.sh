# The programs' answers to a newcomer's mistakes and to output that cannot be written (issue 29),
# one case per ctest test:
#   bash pd_cli_inputs_test.sh CASE PD_DIAG PD_REMOTE PD_CONSOLE
# Each case runs in a fresh, empty folder, as a fresh clone would.
set -u
case_name=$1 diag=$2 remote=$3 console=$4
here=$(cd "$(dirname "$0")" && pwd)
source "$here/diag_expect.sh"   # fail, expect_rc (on $diag)

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || fail "no temp folder"

# expect_prog_rc RC TEXT PROGRAM args...: the exit status, one line on stderr naming TEXT. An
# endless read or a run that never starts its checks (the old behaviour) ends in 30 s, as 124.
expect_prog_rc() {
  local rc=$1 text=$2; shift 2
  local err; err=$(timeout 30 "$@" 2>&1 >/dev/null); local got=$?
  [[ $got -eq $rc ]] || fail "$* exited $got, expected $rc ($err)"
  [[ $(printf '%s\n' "$err" | wc -l) -eq 1 ]] || fail "$*: expected one line on stderr, got: $err"
  [[ $err == *"$text"* ]] || fail "$*: stderr '$err' does not name '$text'"
}

keys() {   # the key pairs the sites need, quietly
  "$diag" keygen keys/remote 2>/dev/null && "$diag" keygen keys/console 2>/dev/null || fail "keygen failed"
}

case $case_name in
keygen_makes_its_folder)
  # The README's first two-site command, on a fresh clone: no keys/ folder yet.
  err=$("$diag" keygen keys/remote 2>&1 >/dev/null) || fail "keygen keys/remote: $err"
  [[ -f keys/remote.key && -f keys/remote.pub ]] || fail "no key pair in keys/: $(ls -la keys 2>&1)"
  [[ $(stat -c %a keys) == 700 ]] || fail "keys/ is mode $(stat -c %a keys), expected 700 (it holds a secret)"
  [[ $(stat -c %a keys/remote.key) == 600 ]] || fail "keys/remote.key is mode $(stat -c %a keys/remote.key)"
  [[ $err == *"created the folder keys (mode 0700)"* ]] || fail "keygen did not say it made keys/: $err"
  # The second pair goes into the folder that is now there, without a word about it.
  err=$("$diag" keygen keys/console 2>&1 >/dev/null) || fail "keygen keys/console: $err"
  [[ $err != *"created the folder"* ]] || fail "keygen claims to have made keys/ again: $err"
  # Deeper: every missing folder, each private.
  "$diag" keygen site/a/b/remote 2>/dev/null || fail "keygen site/a/b/remote failed"
  for d in site site/a site/a/b; do
    [[ $(stat -c %a $d) == 700 ]] || fail "$d is mode $(stat -c %a $d), expected 700"
  done
  ;;
keygen_refuses_a_base_without_a_name)
  expect_rc 2 "BASE '' names no file" keygen ''
  expect_rc 2 "BASE 'keys/' names no file" keygen keys/
  expect_rc 2 "names no file" keygen keys/..
  [[ -z $(ls -A) ]] || fail "keygen wrote files for a base without a name: $(ls -A)"
  ;;
public_key_given_as_secret_key)
  keys
  expect_prog_rc 2 "--key: keys/remote.pub: this is a public key; give the secret key keys/remote.key" \
    "$remote" --key keys/remote.pub --allow keys/console.pub
  expect_prog_rc 2 "--key: keys/console.pub: this is a public key; give the secret key keys/console.key" \
    "$console" --key keys/console.pub --server-key keys/remote.pub
  ;;
key_files_that_are_folders_or_endless)
  keys
  expect_prog_rc 2 "--key: keys: is a folder, not a key file" "$remote" --key keys --allow keys/console.pub
  expect_prog_rc 2 "--allow: /dev/zero: larger than 1 MiB: too large for a key file" \
    "$remote" --key keys/remote.key --allow /dev/zero
  expect_prog_rc 2 "--server-key: keys: is a folder, not a key file" \
    "$console" --key keys/console.key --server-key keys
  ;;
map_folder_checked_at_the_start)
  keys
  touch afile
  expect_prog_rc 2 "--map: afile/x.map: $work/afile is a file, not a folder" \
    "$remote" --key keys/remote.key --allow keys/console.pub --duration 1 --map afile/x.map
  expect_prog_rc 2 "--map: nowhere/x.map: the folder $work/nowhere does not exist" \
    "$remote" --key keys/remote.key --allow keys/console.pub --duration 1 --map nowhere/x.map
  mkdir maps
  expect_prog_rc 2 "--map: maps/: is a folder: give the map's file, e.g. maps/remote.map" \
    "$remote" --key keys/remote.key --allow keys/console.pub --duration 1 --map maps/
  if [[ $(id -u) -ne 0 ]]; then   # root writes anywhere
    mkdir locked && chmod 500 locked
    expect_prog_rc 2 "the folder $work/locked is not writable" \
      "$remote" --key keys/remote.key --allow keys/console.pub --duration 1 --map locked/x.map
  fi
  ;;
output_that_cannot_be_written)
  # Standard output on a full disk: the output is lost, so the program did not do its job:
  # exit 1 with one line saying so, never exit 0 in silence nor an "internal error".
  for cmd in "$diag --help" "$diag can --help" "$remote --help" "$console --help" "$(dirname "$diag")/pd-sim --print-config"; do
    err=$($cmd 2>&1 >/dev/full); got=$?
    [[ $got -eq 1 ]] || fail "$cmd > /dev/full exited $got, expected 1 ($err)"
    [[ $err == *": writing the output: No space left on device" && $(printf '%s\n' "$err" | wc -l) -eq 1 ]] \
      || fail "$cmd > /dev/full: stderr '$err'"
  done
  ;;
trace_that_cannot_be_written)
  # The process that drives the arm must not die of its trace: the run goes on to its end,
  # the lost lines counted in the status and done lines, and the exit status says the trace
  # is incomplete.
  keys
  LP_NUM_THREADS=0 timeout 60 "$remote" --key keys/remote.key --allow keys/console.pub --listen 'tcp://127.0.0.1:*' \
    --trace /dev/full --duration 3 --status-every 1 2>remote.log
  rc=$?
  [[ $rc -eq 1 ]] || fail "pd-remote --trace /dev/full exited $rc, expected 1: $(cat remote.log)"
  grep -q "pd-remote: done: .*; trace: [0-9]* of [0-9]* lines not written (/dev/full: No space left on device)" remote.log \
    || fail "the done line does not count the trace's lost lines: $(cat remote.log)"
  grep -v "done:" remote.log | grep -q "holds, link .*; trace: [0-9]* of [0-9]* lines not written" \
    || fail "no status line counts the trace's lost lines: $(cat remote.log)"
  grep -q "pd-remote: --trace: /dev/full is incomplete: [0-9]* of [0-9]* lines not written" remote.log \
    || fail "no closing line says the trace is incomplete: $(cat remote.log)"
  ! grep -q "terminate called\|internal error" remote.log || fail "pd-remote died of its trace: $(cat remote.log)"
  # A named pipe: pd-remote never waits on it. With no reader it does not start (rather than
  # block in open); with a reader that stops reading, the lines that do not fit are dropped
  # and counted, and the run ends on time.
  mkfifo trace.fifo
  expect_prog_rc 2 "--trace: trace.fifo: a pipe with no reader: start its reader first" \
    "$remote" --key keys/remote.key --allow keys/console.pub --listen 'tcp://127.0.0.1:*' --trace trace.fifo --duration 1
  exec 3<>trace.fifo   # holds the pipe open (Linux opens a FIFO read-write at once) and reads nothing
  start=$SECONDS
  LP_NUM_THREADS=0 timeout 60 "$remote" --key keys/remote.key --allow keys/console.pub --listen 'tcp://127.0.0.1:*' \
    --trace trace.fifo --duration 5 2>fifo.log
  rc=$?
  exec 3>&-
  [[ $rc -eq 1 ]] || fail "pd-remote --trace to a pipe nobody reads exited $rc, expected 1: $(cat fifo.log)"
  (( SECONDS - start < 25 )) || fail "pd-remote waited on its trace's pipe: $((SECONDS - start)) s for a 5 s run"
  grep -q "pd-remote: --trace: trace.fifo is incomplete: [0-9]* of [0-9]* lines not written (a pipe whose reader is not keeping up" fifo.log \
    || fail "the closing line does not say the pipe's reader fell behind: $(cat fifo.log)"
  ;;
hid_outputs_and_configs_that_are_folders)
  mkdir adir
  expect_rc 2 "record: --out: adir is a folder" hid record --backend sim 1209:0001 --out adir --count 1
  expect_rc 1 "adir: is a folder, not a master configuration" \
    hid dump --backend sim 046d:c626 --master --master-config adir --count 1
  ;;
every_diag_command_answers_help)
  # Each tool and each command answers --help with its own usage, on stdout, exit 0.
  for tc in "base decode" "can decode" "can dump" "can send" "wam probe" "wam get" "wam set" "hid list" "hid descriptor" "hid dump" \
            "hid record" "hid replay" "camera list" "camera info" "camera grab" "camera calibrate" "camera handeye" \
            "camera udev-rule"; do
    read -r tool cmd <<<"$tc"
    out=$("$diag" $tool $cmd --help 2>err.txt); rc=$?
    [[ $rc -eq 0 ]] || fail "pd-diag $tool $cmd --help exited $rc: $(cat err.txt)"
    [[ ! -s err.txt ]] || fail "pd-diag $tool $cmd --help wrote to stderr: $(cat err.txt)"
    [[ $out == *"  $tool $cmd"* ]] || fail "pd-diag $tool $cmd --help does not show its usage: $out"
    # Its own usage: no other command's entry.
    others=$(printf '%s\n' "$out" | grep "^  $tool " | grep -v "^  $tool $cmd\b")
    [[ -z $others ]] || fail "pd-diag $tool $cmd --help shows other commands too: $others"
  done
  for tool in can wam hid camera keygen base; do
    out=$("$diag" $tool --help 2>err.txt); rc=$?
    [[ $rc -eq 0 && ! -s err.txt ]] || fail "pd-diag $tool --help exited $rc: $(cat err.txt)"
    [[ $out == "usage: pd-diag $tool"* ]] || fail "pd-diag $tool --help: $out"
  done
  [[ $("$diag" camera --help) == *"camera udev-rule"* ]] || fail "camera --help lacks a command"
  [[ $("$diag" can decode --help) != *"--bus"* ]] || fail "can decode --help lists --bus, which decode does not take"
  [[ $("$diag" wam get --help) == *"--bus"* ]] || fail "wam get --help does not list --bus"
  # A command the tool does not have is still refused, --help or not.
  expect_rc 2 "'frob': unknown command" can frob --help
  ;;
*)
  fail "unknown case $case_name"
  ;;
esac
echo "ok: $case_name"
