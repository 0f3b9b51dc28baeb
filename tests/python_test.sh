#!/usr/bin/env bash
# One file of the Python package's tests: python_test.sh PYTHON TEST_FILE.
# Exit 77 (skipped) when PYTHON has no pytest (Debian: python3-pytest).
set -u
python=$1 file=$2
if ! "$python" -c 'import pytest' 2>/dev/null; then
  echo "SKIP: pytest is not available to $python (Debian: apt-get install python3-pytest)"
  exit 77
fi
# Byte code in a temporary folder: nothing is written into the source tree.
cache=$(mktemp -d)
trap 'rm -rf "$cache"' EXIT
PYTHONPYCACHEPREFIX=$cache "$python" -m pytest -q -p no:cacheprovider "$file"
