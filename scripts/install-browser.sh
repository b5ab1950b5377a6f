#!/usr/bin/env bash
# Install Debian's chromium + chromium-driver when missing (the viewer tests drive them).
# Exit 0 when both are there (already, or installed now). Otherwise say why on stderr and exit 1;
# the viewer's browser tests then skip with the reason (hiro.viewer.browser.unavailable_reason).
set -u
have() { command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; }
have && exit 0
if [ "$(id -u)" != "0" ]; then
  echo "browser: not root, cannot apt-get install chromium chromium-driver" >&2
  exit 1
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "browser: no apt-get here (the viewer tests use Debian's chromium + chromium-driver)" >&2
  exit 1
fi
log=$(mktemp)
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >"$log" 2>&1 || true
if ! apt-get install -y -qq chromium chromium-driver >>"$log" 2>&1; then
  echo "browser: apt-get install chromium chromium-driver failed: $(tail -n 1 "$log")" >&2
  rm -f "$log"
  exit 1
fi
rm -f "$log"
have
