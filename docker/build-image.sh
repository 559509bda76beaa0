#!/usr/bin/env bash
# Builds the saic image from the host's build: no registry, no package download. The base image
# comes from docker/build-base.sh (cached); the binaries are staged from the build folder and
# copied in by docker/Dockerfile (no apt in it), so with a cached base this takes seconds.
#   docker/build-image.sh [--build DIR] [--tag saic:latest] [--base IMAGE]
# Prints the duration of each stage (base, staging, docker build, check) on stderr and the
# image's tag on stdout. The check runs `ldd` on every binary inside the image (a missing
# library fails the build) and `saic-lab --help`.
# The image holds /etc/saic/binaries.sha256 (the staged binaries' hashes, which the tests compare
# with the host's) and /etc/saic/source (git describe of the work tree).
# Environment: SAIC_BUILD_DIR (default <repo>/build), SAIC_DOCKER_CACHE (see build-base.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${SAIC_BUILD_DIR:-$root/build} tag=saic:latest base=""
while (($#)); do
  case $1 in
    --build) build=$2; shift 2 ;;
    --tag) tag=$2; shift 2 ;;
    --base) base=$2; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "build-image.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
say() { echo "build-image.sh: $*" >&2; }
now() { date +%s%N; }
secs() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", (b - a) / 1e9 }'; }
docker info >/dev/null 2>&1 || { say "docker is not usable here (docker info failed)"; exit 1; }

# Where each binary is in the build folder (the targets' folders of CMake).
binaries=(environment/saic-environment channel/saic-channel agents/saic-agent
          coordinator/saic-coordinator tools/ctl/saic-ctl tools/lab/saic-lab web/saic-web)
for b in "${binaries[@]}"; do
  [[ -x $build/$b ]] || { say "$build/$b is missing: build the project first (tools/build.sh)"; exit 1; }
done

t_all=$(now) t=$(now)
[[ -n $base ]] || base=$("$here/build-base.sh")
say "base $base: $(secs "$t") s"

t=$(now)
cache=${SAIC_DOCKER_CACHE:-/var/cache/saic-docker}
mkdir -p "$cache"
stage=$(mktemp -d "$cache/stage.XXXXXX")
trap 'rm -rf "$stage"' EXIT
bin=$stage/root/usr/local/bin etc=$stage/root/etc/saic
mkdir -p "$bin" "$etc/configs"
for b in "${binaries[@]}"; do cp -p "$build/$b" "$bin/"; done
(cd "$bin" && sha256sum saic-*) >"$etc/binaries.sha256"
install -m 755 "$here/saic-entry.sh" "$bin/saic-entry"
cp "$here/dds.xml" "$etc/dds.xml"
cp "$here"/configs/*.pbtxt "$root"/launch/configs/*.pbtxt "$etc/configs/"
source=$(git -C "$root" describe --always --dirty 2>/dev/null || echo unknown)
echo "$source" >"$etc/source"
cp "$here/Dockerfile" "$stage/Dockerfile"
say "staged $(du -sh "$stage" | cut -f1) from $build: $(secs "$t") s"

t=$(now)
previous=$(docker image inspect -f '{{.Id}}' "$tag" 2>/dev/null || true)
# The legacy builder (no BuildKit: this engine has no buildx); the context is the staging folder.
DOCKER_BUILDKIT=0 docker build -q --build-arg BASE="$base" -t "$tag" "$stage" >"$stage.log" 2>&1 || { say "docker build failed: $(cat "$stage.log")"; rm -f "$stage.log"; exit 1; }
rm -f "$stage.log"
id=$(docker image inspect -f '{{.Id}}' "$tag")
say "docker build $tag: $(secs "$t") s"
# The image it replaced, once no tag names it any more and no container uses it.
if [[ -n $previous && $previous != "$id" &&
      -z $(docker image inspect -f '{{join .RepoTags ""}}' "$previous" 2>/dev/null) ]]; then
  t=$(now)
  docker rmi "$previous" >/dev/null 2>&1 || true
  say "removed the image it replaced: $(secs "$t") s"
fi

t=$(now)
checked=$cache/checked-$(tr -c 'A-Za-z0-9._-' '_' <<<"$tag")
if [[ $(cat "$checked" 2>/dev/null) == "$id" ]]; then
  say "unchanged image, checked before: $(secs "$t") s"
  say "image $tag ($source) in $(secs "$t_all") s"
  echo "$tag"
  exit 0
fi
check=$(docker run --rm --network none --entrypoint /bin/sh "$tag" -c \
  'for b in /usr/local/bin/saic-*; do [ "$b" = /usr/local/bin/saic-entry ] && continue
     ldd "$b" | grep "not found" | sed "s|^|$b: |"; done; saic-lab --help >/dev/null || echo "saic-lab does not run"' 2>&1) ||
  check="docker run failed: $check"
[[ -z $check ]] || { say "the image is broken: $check"; exit 1; }
echo "$id" >"$checked"
say "checked (every library found, saic-lab runs): $(secs "$t") s"
say "image $tag ($source) in $(secs "$t_all") s"
echo "$tag"
