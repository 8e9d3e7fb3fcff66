#!/usr/bin/env bash
# `edmd view` in headless Chromium: load the page, press play (the page's #play hook clicks the
# Play button on load), let 3 s of virtual time pass, read the page's own state from the DOM
# and keep a screenshot.
#
#   EDMD=path/to/edmd bash crates/edmd-cli/tests/view_chromium.sh
#
# Installs Debian's chromium if it is missing (apt-get; needs root). Exits 0 with a line
# starting "SKIPPED:" where Chromium cannot be had. The screenshot is kept in
# ${EDMD_ARTEFACTS:-target/test-artefacts}/view-chromium.png.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
edmd="${EDMD:-$root/target/debug/edmd}"
art="${EDMD_ARTEFACTS:-$root/target/test-artefacts}"
mkdir -p "$art"

browser=""
for b in chromium chromium-browser; do
  if command -v "$b" >/dev/null 2>&1; then browser="$b"; break; fi
done
if [ -z "$browser" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing chromium from Debian"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null 2>&1 || true
  fi
  command -v chromium >/dev/null 2>&1 && browser=chromium
fi
if [ -z "$browser" ]; then
  echo "SKIPPED: chromium is not installed and cannot be installed here"
  exit 0
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$edmd" view "$root/scenes/chain-box.json" --to 40 --frames 200 -o "$work/view.html"

flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run
       --disable-background-networking --disable-component-update --disable-sync
       --virtual-time-budget=3000)
url="file://$work/view.html#play"
"$browser" "${flags[@]}" --user-data-dir="$work/profile1" --dump-dom "$url" \
  > "$work/dom.html" 2>"$work/chromium.log" || { cat "$work/chromium.log"; exit 1; }
body="$(grep -o '<body[^>]*>' "$work/dom.html" | head -1)"
echo "page state: $body"
advanced="$(sed -n 's/.*data-advanced="\([0-9]*\)".*/\1/p' <<<"$body")"
playing="$(sed -n 's/.*data-playing="\([a-z]*\)".*/\1/p' <<<"$body")"
frame="$(sed -n 's/.*data-frame="\([0-9]*\)".*/\1/p' <<<"$body")"
if [ -z "$advanced" ] || [ "$advanced" -lt 10 ] || [ "$playing" != true ] || [ "$frame" = 0 ]; then
  echo "FAILED: the page did not play (advanced=$advanced playing=$playing frame=$frame)"
  exit 1
fi
"$browser" "${flags[@]}" --user-data-dir="$work/profile2" --window-size=960,320 \
  --screenshot="$art/view-chromium.png" "$url" >/dev/null 2>>"$work/chromium.log" || { cat "$work/chromium.log"; exit 1; }
test -s "$art/view-chromium.png" || { echo "FAILED: no screenshot"; exit 1; }
echo "ok: $advanced frames advanced; screenshot $art/view-chromium.png"
