#!/usr/bin/env bash
# Regenerate the two constraints files from pyproject.toml with uv (`pip install uv`).
#
#   constraints/ci.txt            today's newest versions of everything CI installs
#                                 (core dependencies and the test, robots, docs and sim extras)
#   constraints/lower-bounds.txt  the same set with every dependency that pyproject.toml names
#                                 at the lowest version its range allows (uv's lowest-direct)
#
# Both target CPython 3.11 (the oldest Python kbtool supports) on x86-64 Linux with glibc 2.36
# (Debian 12, the CI machine; Open3D 0.19 and newer need glibc 2.35).
# Run it from anywhere after changing a dependency in pyproject.toml, then run the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
common=(pyproject.toml --extra test --extra robots --extra docs --extra sim
        --python-version 3.11 --python-platform x86_64-manylinux_2_36 --quiet)
uv pip compile "${common[@]}" --upgrade -o constraints/ci.txt
uv pip compile "${common[@]}" --upgrade --resolution lowest-direct -o constraints/lower-bounds.txt
