#!/bin/sh
# Installs the web package's pinned development dependencies (three, @gltf-transform/core and extensions,
# draco3dgltf, playwright-core, typescript and @types/three: src/web/package-lock.json) into src/web/node_modules. playwright-core drives
# Debian's /usr/bin/chromium (apt package chromium, .ci/install-deps); it never downloads a browser.
set -eu
cd "$(dirname "$0")/../../src/web"
PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund
