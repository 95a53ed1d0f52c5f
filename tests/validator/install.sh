#!/bin/sh
# Installs the pinned glTF-Validator from package-lock.json into tests/validator/node_modules.
set -eu
cd "$(dirname "$0")"
npm ci --no-audit --no-fund
