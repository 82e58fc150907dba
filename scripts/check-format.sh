#!/usr/bin/env bash
# Fails when a C++ file of the project differs from what .clang-format asks for.
set -euo pipefail
cd "$(dirname "$0")/.."
files=$(git ls-files '*.hpp' '*.cpp' '*.h' 2>/dev/null || true)
[ -n "$files" ] || files=$(find include tests benchmarks examples -name '*.[hc]pp')
clang-format --dry-run --Werror $files
echo "format check: $(echo "$files" | wc -w) files clean"
