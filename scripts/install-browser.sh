#!/usr/bin/env bash
# Install Debian's chromium + chromium-driver when missing (the viewer tests drive them).
set -u
if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then
  exit 0
fi
if [ "$(id -u)" != "0" ]; then
  echo "browser: not root, cannot apt-get install chromium" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >/dev/null 2>&1 || true
apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1
command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1
