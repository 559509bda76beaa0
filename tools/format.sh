#!/usr/bin/env bash
# Formats every C++ and protobuf source of the repository with its .clang-format (Debian's
# clang-format, the version of the project's clang; tools/setup.sh installs it).
#   tools/format.sh          rewrite the files in place
#   tools/format.sh --check  change nothing; list the files that would change and exit 1 if any
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
command -v clang-format >/dev/null || {
  echo "format: clang-format is missing (tools/setup.sh installs it)" >&2
  exit 2
}
# Tracked files and new ones not yet added (but not ignored ones).
mapfile -t files < <(git ls-files --cached --others --exclude-standard '*.cc' '*.h' '*.proto')
if [[ ${1:-} == --check ]]; then
  bad=()
  for f in "${files[@]}"; do
    clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
  done
  if ((${#bad[@]} > 0)); then
    echo "format: ${#bad[@]} of ${#files[@]} files are not formatted (run tools/format.sh):" >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
  fi
  echo "format: all ${#files[@]} files formatted ($(clang-format --version))"
else
  clang-format -i "${files[@]}"
  echo "format: formatted ${#files[@]} files"
fi
