#!/usr/bin/env bash
# Make a headless Chromium ready for the viewer's browser tests and print its path.
#
# Used by `make test`: prints $W2M_TEST_BROWSER when set, else the Chromium on PATH; when there is
# none, installs Debian's `chromium` package (needs root and the package registry) and prints
# /usr/bin/chromium. Playwright's Python package drives it (`executable_path=`); no browser is ever
# downloaded by Playwright. On any failure it prints nothing on stdout and says why on stderr; the
# browser tests are then skipped (or fail, in CI, where W2M_REQUIRE_BROWSER=1).
set -u
say() { echo "dev-browser: $*" >&2; }
if [ -n "${W2M_TEST_BROWSER:-}" ]; then echo "$W2M_TEST_BROWSER"; exit 0; fi
found() { for b in chromium chromium-browser google-chrome; do command -v "$b" && return 0; done; return 1; }
if path=$(found); then echo "$path"; exit 0; fi
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  say "installing Debian's chromium"
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } >&2 \
    || { say "could not install chromium"; exit 0; }
else
  say "no Chromium on PATH and this user cannot install one (apt-get install chromium)"
  exit 0
fi
if path=$(found); then echo "$path"; else say "chromium was installed but is not on PATH"; fi
