#!/usr/bin/env bash
# Headless Chromium for the browser tests (tests/browser.py): Debian's package, installed when
# missing and this user may (root, as CI is); otherwise the browser tests skip with the reason.
# Playwright itself comes with the dev extra and drives this Chromium (no download of its own).
set -u
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
    exit 0
fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    (apt-get update -q && apt-get install -y -q chromium) >/dev/null 2>&1 \
        || echo "install_browser: apt-get could not install chromium; the browser tests skip" >&2
else
    echo "install_browser: chromium missing and not root; the browser tests skip" >&2
fi
exit 0
