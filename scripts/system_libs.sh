#!/usr/bin/env bash
# Make sure the shared libraries open3d's wheel links against are present.
# Installs the missing ones with apt-get when we are root; otherwise says exactly what to install.
set -eu
declare -A pkg=(
  [libusb-1.0.so.0]=libusb-1.0-0
  [libGL.so.1]=libgl1
  [libEGL.so.1]=libegl1
  [libX11.so.6]=libx11-6
  [libudev.so.1]=libudev1
  [libgomp.so.1]=libgomp1
)
missing=()
for lib in "${!pkg[@]}"; do
  if ! ldconfig -p 2>/dev/null | grep -q "^[[:space:]]*$lib "; then
    missing+=("${pkg[$lib]}")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing system libraries open3d needs: ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "open3d needs system libraries that are missing: ${missing[*]}" >&2
  echo "install them, e.g.: sudo apt-get install ${missing[*]}" >&2
  exit 1
fi
