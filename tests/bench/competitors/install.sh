#!/bin/sh
# Installs the pinned competitor tools (gltfpack, glTF-Transform) from package-lock.json into node_modules/.
set -eu
cd "$(dirname "$0")"
npm ci --no-audit --no-fund
