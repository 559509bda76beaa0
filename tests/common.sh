# Sourced by the libraries of the multi-process tests (tests/dds/lib.sh, tests/docker/lib.sh):
# what they share.

fail() {
  echo "FAIL: $*"
  exit 1
}

# await_log FILE PATTERN [SECONDS] [PID]: waits until PATTERN (grep) appears in FILE, at most
# SECONDS (default 60: generous, for the sanitizer build; a healthy run takes a few seconds);
# with PID, gives up as soon as that process is gone (so a wait as long as the process's own
# limit costs nothing when it fails early).
await_log() {
  local end=$((SECONDS + ${3:-60}))
  until grep -q "$2" "$1" 2>/dev/null; do
    ((SECONDS < end)) || return 1
    [[ -z ${4:-} ]] || kill -0 "$4" 2>/dev/null || { grep -q "$2" "$1" 2>/dev/null && return 0; return 1; }
    sleep 0.1
  done
}
