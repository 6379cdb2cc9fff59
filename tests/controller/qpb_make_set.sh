#!/bin/sh
# The qp-bench fixture (tests/controller/CMakeLists.txt): generate the problems, let
# python3-cvxopt solve them, certify the references with the C++ KKT checker.
#   qpb_make_set.sh QPB_GENERATE PYTHON QPB_REFERENCE_PY DIR
set -eu
generate=$1 python=$2 reference=$3 dir=$4
rm -rf "$dir"
mkdir -p "$dir"
"$generate" --problems "$dir"
"$python" "$reference" "$dir"
"$generate" --certify "$dir"
