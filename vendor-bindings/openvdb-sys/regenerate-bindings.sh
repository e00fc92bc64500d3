#!/bin/sh
# Regenerates src/bindings.rs from include/firehair_vdb.h with the bindgen CLI.
#
# Needs: `cargo install bindgen-cli --version 0.73.2 --locked` and libclang
# (Debian: libclang-dev). Normal builds never run this: the output is committed.
#
# Usage: regenerate-bindings.sh [OUTPUT]   (default: src/bindings.rs)
# tests/vdb_bindings.rs runs it into a temporary file and compares.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-"$here/src/bindings.rs"}
want=0.73.2
have=$(bindgen --version | awk '{print $2}')
if [ "$have" != "$want" ]; then
    echo "regenerate-bindings.sh: bindgen $want expected, found $have" >&2
    exit 2
fi
bindgen "$here/include/firehair_vdb.h" \
    --allowlist-function 'fh_vdb_.*' \
    --allowlist-type 'FhVdb.*' \
    --allowlist-var 'FH_VDB_.*' \
    --output "$out" \
    -- -x c -std=c11
