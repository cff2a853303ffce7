#!/usr/bin/env bash
# Installs Debian's headless Chromium for the replay screenshot test when it is missing.
# Never fails the build by itself: the browser test skips with a reason if chromium is absent.
set -u
if command -v chromium >/dev/null 2>&1; then exit 0; fi
SUDO=""
if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
echo "installing chromium for the replay screenshot test (apt-get)..."
($SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null) \
  || echo "warning: chromium could not be installed; the browser test will be skipped"
exit 0
