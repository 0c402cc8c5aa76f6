#!/usr/bin/env bash
# Build the Pinocchio speed baseline against the headers/libraries of the `pin`
# wheel (cmeel packages under site-packages/cmeel.prefix). Opt-in; needs
#   pip install pin cmeel-eigen cmeel-urdfdom-headers
# (Eigen and urdfdom headers are not pulled in by pin)
# and a C++17 compiler (g++).
#
#   tools/pinocchio-bench/build.sh [OUT_BINARY]      default /tmp/pinocchio-bench/bench
#
# Builds two programs (about 4 minutes on 2 cores): OUT_BINARY (bench.cpp, -O3
# -march=native) and urdf2model next to it (urdf2model.cpp, -O3, default ABI).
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
conv="$(dirname "$out")/urdf2model"
common=(-std=c++17 -O3 "${defs[@]}" -isystem "$inc" -isystem "$inc/eigen3" -isystem "$inc/urdfdom_headers")
link=(-L"$lib" -Wl,-rpath,"$lib")
set -x
# the converter: default x86-64 flags = the wheel's Eigen ABI; links the wheel's URDF parser
"$CXX" "${common[@]}" "$here/urdf2model.cpp" -o "$conv" \
    "${link[@]}" -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -lconsole_bridge -ltinyxml2 \
    -lboost_serialization &
pid=$!
# the benchmark: -march=native, header-only pinocchio, no pinocchio library
# shellcheck disable=SC2086
"$CXX" "${common[@]}" -march=native ${CXXFLAGS_EXTRA:-} "$here/bench.cpp" -o "$out" \
    "${link[@]}" -lboost_serialization
wait "$pid"
set +x
echo "built $out and $conv"
