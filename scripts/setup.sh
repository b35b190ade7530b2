#!/usr/bin/env bash
# Installs what Lucent needs on a fresh Debian/Ubuntu machine: Vulkan loader, a CPU Vulkan driver
# with ray tracing (Mesa lavapipe >= 24.1), the Khronos validation layer, glslc, and the
# glTF-Validator (npm) used by the save tests. Idempotent: does nothing that is already done.
# On a machine whose Vulkan driver already offers ray tracing, no driver is installed.
set -euo pipefail

need_root() { if [ "$(id -u)" -ne 0 ]; then echo "sudo"; fi; }
SUDO=$(need_root)

codename() { . /etc/os-release; echo "${VERSION_CODENAME:-}"; }
distro() { . /etc/os-release; echo "${ID:-}"; }

have_rt_driver() {
  command -v vulkaninfo >/dev/null 2>&1 || return 1
  # Capture first: with pipefail, grep -q closing the pipe early would fail the check.
  local info; info=$(vulkaninfo 2>/dev/null || true)
  grep -q VK_KHR_ray_tracing_pipeline <<<"$info"
}

# Adds "<codename>-backports" by copying the machine's own apt source entry for <codename>,
# so no registry host is ever written here.
add_backports() {
  local cn="$1" target=/etc/apt/sources.list.d/lucent-backports.sources
  [ -f "$target" ] && return 0
  if grep -rqsE "^[^#]*(Suites:.*[[:space:]]|deb .*[[:space:]])${cn}-backports([[:space:]]|$)" \
      /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null; then
    return 0
  fi
  local tmp; tmp=$(mktemp)
  local src
  for src in /etc/apt/sources.list.d/*.sources; do
    [ -f "$src" ] || continue
    # First deb822 stanza whose Suites line names the bare codename.
    awk -v cn="$cn" '
      BEGIN { RS=""; FS="\n" }
      {
        keep = 0
        for (i = 1; i <= NF; i++) if ($i ~ /^Suites:/) { n = split($i, s, /[ \t]+/); for (j = 2; j <= n; j++) if (s[j] == cn) keep = 1 }
        if (keep && !done) {
          for (i = 1; i <= NF; i++) {
            if ($i ~ /^#/) continue
            if ($i ~ /^Suites:/) print "Suites: " cn "-backports"; else print $i
          }
          done = 1
        }
      }' "$src" >"$tmp"
    [ -s "$tmp" ] && break
  done
  if [ ! -s "$tmp" ] && [ -f /etc/apt/sources.list ]; then
    # One-line format: "deb [opts] URI codename components".
    awk -v cn="$cn" '$1 == "deb" { for (i = 2; i <= NF; i++) if ($i == cn) { $i = cn "-backports"; print; exit } }' \
      /etc/apt/sources.list >"$tmp.list"
    if [ -s "$tmp.list" ]; then
      $SUDO install -m 0644 "$tmp.list" /etc/apt/sources.list.d/lucent-backports.list
      rm -f "$tmp" "$tmp.list"
      return 0
    fi
    rm -f "$tmp.list"
  fi
  if [ ! -s "$tmp" ]; then
    echo "setup: could not find an apt source for '$cn' to derive '$cn-backports' from" >&2
    rm -f "$tmp"; return 1
  fi
  $SUDO install -m 0644 "$tmp" "$target"
  rm -f "$tmp"
}

missing_pkgs() {
  local p
  for p in "$@"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"; done
}

mesa_version_ok() {
  local v; v=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)
  [ -n "$v" ] && dpkg --compare-versions "$v" ge 24.1
}

# xvfb + xdotool: the `lucent view` window tests run under a virtual X server with real X input;
# weston: one runs on Wayland, under its headless compositor.
# g++: the meshopt crate builds meshoptimizer's C++ decoders (EXT_meshopt_compression).
base_pkgs=(libvulkan1 vulkan-validationlayers glslc vulkan-tools xvfb xdotool weston g++)
updated=0
apt_update() { if [ "$updated" -eq 0 ]; then $SUDO apt-get update -qq; updated=1; fi; }

missing=$(missing_pkgs "${base_pkgs[@]}")
if [ -n "$missing" ]; then
  apt_update
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
fi

if ! have_rt_driver; then
  cn=$(codename)
  if [ "$(distro)" = "debian" ] && [ -n "$cn" ] && ! mesa_version_ok; then
    add_backports "$cn"
    updated=0
    apt_update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
      -t "${cn}-backports" mesa-vulkan-drivers
  elif ! mesa_version_ok; then
    apt_update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends mesa-vulkan-drivers
  fi
fi

if have_rt_driver; then
  echo "setup: Vulkan ray tracing available"
else
  echo "setup: warning: no Vulkan device with ray tracing; the raster path still works" >&2
fi

# glTF-Validator for the save round-trip tests (npm package gltf-validator).
if ! command -v npm >/dev/null 2>&1; then
  apt_update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nodejs npm
fi
if command -v npm >/dev/null 2>&1; then
  if [ ! -f tools/validator/node_modules/gltf-validator/package.json ] && [ -f tools/validator/package.json ]; then
    (cd tools/validator && npm ci --silent --no-audit --no-fund)
  fi
fi
