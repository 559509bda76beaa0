#!/usr/bin/env bash
# Builds the saic base image without any container registry: a Debian bookworm root made by
# debootstrap (minbase + docker/base-packages.txt, then the suite's updates and security
# updates), packed as a tar in a cache folder and loaded with `docker import`.
#   docker/build-base.sh [--force] [--print-tag]
# The image is saic-base:<hash> (also tagged saic-base:latest), where <hash> is the hash of the
# recipe (this script's recipe version, suite, architecture and package list). A second run
# finds the image and returns at once; with the image gone but the tar in the cache it only
# imports. --force builds the root again (e.g. for newer security updates).
# Environment:
#   SAIC_DOCKER_CACHE  cache folder (default /var/cache/saic-docker):
#                      debs/ (debootstrap's package cache) and rootfs-<hash>.tar
#   SAIC_DEBIAN_MIRROR, SAIC_DEBIAN_SECURITY  archive URIs (default: those of this host's apt
#                      sources that serve bookworm and bookworm-security)
# Needs root (debootstrap, chroot) and debootstrap (installed from Debian's packages if missing).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
suite=bookworm arch=$(dpkg --print-architecture) recipe=1
force=0 print_tag=0
while (($#)); do
  case $1 in
    --force) force=1; shift ;;
    --print-tag) print_tag=1; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "build-base.sh: unknown option $1" >&2; exit 2 ;;
  esac
done

packages=$(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$here/base-packages.txt" | grep -v '^$' | sort -u)
hash=$(printf 'recipe %s\nsuite %s\narch %s\nvariant minbase\nupgrade updates security\n%s\n' \
  "$recipe" "$suite" "$arch" "$packages" | sha256sum | cut -c1-16)
image=saic-base:$hash
if ((print_tag)); then echo "$image"; exit 0; fi

cache=${SAIC_DOCKER_CACHE:-/var/cache/saic-docker}
tarball=$cache/rootfs-$hash.tar
t0=$(date +%s%N) t_lap=$t0
elapsed() { awk -v a="$t0" -v b="$(date +%s%N)" 'BEGIN { printf "%.1f", (b - a) / 1e9 }'; }
# lap: sets lap_text to this stage's seconds and the total so far ("12.3 s, 45.6 s in all").
lap() {
  local n
  n=$(date +%s%N)
  lap_text=$(awk -v a="$t_lap" -v b="$n" -v z="$t0" 'BEGIN { printf "%.1f s, %.1f s in all", (b - a) / 1e9, (b - z) / 1e9 }')
  t_lap=$n
}
say() { echo "build-base.sh: $*" >&2; }

docker info >/dev/null 2>&1 || { say "docker is not usable here (docker info failed)"; exit 1; }
cached() {
  ((!force)) && docker image inspect "$image" >/dev/null 2>&1 || return 1
  docker tag "$image" saic-base:latest
  say "$image exists (cached), $(elapsed) s"
  echo "$image"
}
cached && exit 0

mkdir -p "$cache/debs"
exec 9>"$cache/lock"
flock 9  # one build at a time per cache
cached && exit 0  # built by the run we waited for

# host_uri SUITE: the first URI of this host's apt sources (deb822 or one-line) serving SUITE.
host_uri() {
  local suite=$1 f
  for f in /etc/apt/sources.list.d/*.sources; do
    [[ -f $f ]] || continue
    awk -v want="$suite" '
      function flush() { if (deb && ok && uri != "") { print uri; found = 1; exit } deb = ok = 0; uri = "" }
      /^#/ { next }
      /^[[:space:]]*$/ { flush(); next }
      tolower($1) == "types:" { for (i = 2; i <= NF; i++) if ($i == "deb") deb = 1 }
      tolower($1) == "uris:" { uri = $2 }
      tolower($1) == "suites:" { for (i = 2; i <= NF; i++) if ($i == want) ok = 1 }
      END { if (!found) flush() }' "$f"
  done
  cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null |
    awk -v want="$suite" '$1 == "deb" { i = 2; if ($2 ~ /^\[/) while ($i !~ /\]$/) i++; if ($2 ~ /^\[/) i++
                                        if ($(i+1) == want) print $i }' || true
}
mirror=${SAIC_DEBIAN_MIRROR:-$(host_uri "$suite" | sed -n 1p)}
security=${SAIC_DEBIAN_SECURITY:-$(host_uri "$suite-security" | sed -n 1p)}
[[ -n $mirror ]] || { say "no apt source for $suite on this host: set SAIC_DEBIAN_MIRROR"; exit 1; }

if ((force)) || [[ ! -s $tarball ]]; then
  command -v debootstrap >/dev/null || {
    say "installing debootstrap (Debian's package)"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null 2>&1 || {
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null
    } || { say "could not install debootstrap"; exit 1; }
  }
  root=$cache/rootfs-$hash.tmp
  unmount_all() {  # whatever debootstrap or chroot left mounted under the root, deepest first
    { findmnt -rn -o TARGET | grep -F "$root/" || true; } | sort -r |
      while read -r m; do umount -l "$m" || true; done
  }
  trap 'unmount_all; rm -rf "$root" "$tarball.part"' EXIT
  unmount_all
  rm -rf "$root"
  say "debootstrap $suite ($arch, minbase + $(wc -w <<<"$packages") packages) from $mirror"
  debootstrap --variant=minbase --arch="$arch" --cache-dir="$cache/debs" \
    --include="$(tr '\n' ',' <<<"$packages" | sed 's/,$//')" \
    "$suite" "$root" "$mirror" >"$cache/debootstrap.log" 2>&1 ||
    { say "debootstrap failed: $(tail -n 5 "$cache/debootstrap.log")"; exit 1; }
  lap; say "debootstrap done: $lap_text"

  # The suite's updates and security updates, so the libraries are at least the host's.
  {
    echo "deb $mirror $suite main"
    echo "deb $mirror $suite-updates main"
    [[ -n $security ]] && echo "deb $security $suite-security main"
  } >"$root/etc/apt/sources.list"
  cp /etc/resolv.conf "$root/etc/resolv.conf"
  mount -t proc proc "$root/proc"
  chroot "$root" /bin/sh -c 'export DEBIAN_FRONTEND=noninteractive LC_ALL=C
    apt-get update -qq && apt-get -y -qq -o Dpkg::Use-Pty=0 upgrade && apt-get clean' \
    >"$cache/upgrade.log" 2>&1 ||
    { say "apt-get upgrade in the root failed: $(tail -n 5 "$cache/upgrade.log")"; exit 1; }
  umount "$root/proc"
  lap; say "updates applied: $lap_text"

  # Leave out what a container gets anyway or never needs.
  rm -rf "$root"/var/lib/apt/lists/* "$root"/var/cache/apt/*.bin "$root"/var/log/*.log \
    "$root"/usr/share/doc/* "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/tmp/*
  : >"$root/etc/resolv.conf"
  echo saic >"$root/etc/hostname"
  # Which versions the image holds (the hash names the recipe, this names the content).
  chroot "$root" dpkg-query -W -f '${Package} ${Version}\n' >"$cache/rootfs-$hash.packages"
  tar --numeric-owner --xattrs -C "$root" -cf "$tarball.part" .
  mv "$tarball.part" "$tarball"
  unmount_all
  rm -rf "$root"
  trap - EXIT
  lap; say "root packed: $tarball ($(du -m "$tarball" | cut -f1) MB): $lap_text"
fi

docker import \
  --change 'ENV LANG=C.UTF-8' \
  --change 'CMD ["/bin/bash"]' \
  --change "LABEL org.saic.base.hash=$hash org.saic.base.suite=$suite" \
  "$tarball" "$image" >/dev/null
docker tag "$image" saic-base:latest
lap; say "imported $image: $lap_text"
echo "$image"
