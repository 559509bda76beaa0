# Sourced by the libraries of the multi-process tests (tests/dds/lib.sh, tests/docker/lib.sh):
# what they share.

fail() {
  echo "FAIL: $*"
  exit 1
}

# await_log FILE PATTERN [SECONDS]: waits until PATTERN (grep) appears in FILE, at most SECONDS
# (default 60: generous, for the sanitizer build; a healthy run takes a few seconds).
await_log() {
  local end=$((SECONDS + ${3:-60}))
  until grep -q "$2" "$1" 2>/dev/null; do
    ((SECONDS < end)) || return 1
    sleep 0.1
  done
}
