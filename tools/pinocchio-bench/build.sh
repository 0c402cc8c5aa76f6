#!/usr/bin/env bash
# Build the Pinocchio speed baseline against the headers/libraries of the `pin`
# wheel (cmeel packages under site-packages/cmeel.prefix). Opt-in; needs
#   pip install pin cmeel-eigen cmeel-urdfdom-headers
# (Eigen and urdfdom headers are not pulled in by pin)
# and a C++17 compiler (g++).
#
#   tools/pinocchio-bench/build.sh [OUT_BINARY]      default /tmp/pinocchio-bench/bench
#
# Environment: PYTHON (python3), CXX (g++), CXXFLAGS_EXTRA.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-/tmp/pinocchio-bench/bench}
PYTHON=${PYTHON:-python3}
CXX=${CXX:-g++}

prefix=$("$PYTHON" - <<'EOF'
import os, sys, site
for d in site.getsitepackages() + [site.getusersitepackages()]:
    p = os.path.join(d, "cmeel.prefix")
    if os.path.isdir(os.path.join(p, "include", "pinocchio")):
        print(p); sys.exit(0)
sys.exit(1)
EOF
) || { echo "build.sh: no cmeel.prefix/include/pinocchio under site-packages: pip install pin" >&2; exit 2; }
if [ ! -f "$prefix/include/eigen3/Eigen/Core" ]; then
    echo "build.sh: no Eigen headers in $prefix/include/eigen3: pip install cmeel-eigen" >&2
    exit 2
fi
if [ ! -f "$prefix/include/urdfdom_headers/urdf_model/model.h" ]; then
    echo "build.sh: no urdfdom headers in $prefix/include/urdfdom_headers: pip install cmeel-urdfdom-headers" >&2
    exit 2
fi
inc="$prefix/include"
lib="$prefix/lib"
# urdfdom_headers version, as pinocchio's cmake config states it
uh=$(grep -o 'PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=[0-9]*;PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=[0-9]*;PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=[0-9]*' \
     "$lib/cmake/pinocchio/pinocchioTargets.cmake" | head -n 1 | tr ';' ' ')
uh=${uh:-"PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=1 PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0"}
# Boost.MPL limits etc. that pinocchio's headers need (pinocchio::pinocchio_headers target)
mpl=$(grep -o '"BOOST_MPL_LIMIT[^"]*"' "$lib/cmake/pinocchio/pinocchioTargets.cmake" | head -n 1 | tr -d '"' | tr ';' ' ')
mpl=${mpl:-"BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30 BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12"}
# PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION is deliberately not defined: the
# algorithms are instantiated in bench.cpp with -O3 -march=native.
defs=(-DNDEBUG -DPINOCCHIO_WITH_URDFDOM)
for d in $mpl; do defs+=("-D$d"); done
for d in $uh; do defs+=("-D$d"); done

mkdir -p "$(dirname "$out")"
set -x
# shellcheck disable=SC2086
"$CXX" -std=c++17 -O3 -march=native "${defs[@]}" ${CXXFLAGS_EXTRA:-} \
    -isystem "$inc" -isystem "$inc/eigen3" -isystem "$inc/urdfdom_headers" \
    "$here/bench.cpp" -o "$out" \
    -L"$lib" -Wl,-rpath,"$lib" -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -lconsole_bridge -ltinyxml2
