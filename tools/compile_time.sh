#!/usr/bin/env bash
# The compile time a user pays for including rotkit: seconds and peak memory
# of one translation unit per case, GCC at -O2 (C++17), best of N runs
# (default 3; `tools/compile_time.sh 1` for one). A measurement, not a test:
# it prints a table and fails only when a case does not compile.
#
#   tools/compile_time.sh [RUNS]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=${1:-3}
cxx=${CXX:-g++}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flags=(-std=c++17 -O2 -DNDEBUG -I"$root/include" -I/usr/include/eigen3 -c)

# Each case: a name, extra flags and a source file.
cat >"$work/eigen.cpp" <<'CPP'
#include <Eigen/Geometry>
Eigen::Matrix3d f(const Eigen::Vector3d& v) { return Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix(); }
CPP
cat >"$work/core.cpp" <<'CPP'
#include <rotkit/rotkit.hpp>
Eigen::Matrix3d f(const Eigen::Vector3d& v) { return rotkit::Rotation<double>::from_rotation_vector(v).as_matrix(); }
CPP
cat >"$work/legoland_include.cpp" <<'CPP'
#include <rotkit/legoland.hpp>
int f() { return 0; }
CPP
cat >"$work/legoland_grouping.cpp" <<'CPP'
#include <rotkit/legoland.hpp>
rotkit::legoland::ManhattanEstimate f(const std::vector<rotkit::legoland::Segment>& s,
                                      const rotkit::legoland::InteriorOrientation& io) {
  return rotkit::legoland::estimate_by_grouping(s, io);
}
CPP
cat >"$work/legoland_camera.cpp" <<'CPP'
#include <rotkit/legoland.hpp>
rotkit::legoland::CameraEstimate f(const std::vector<rotkit::legoland::Segment>& s,
                                   const rotkit::legoland::ImageSize& size) {
  return rotkit::legoland::estimate_camera(s, size);
}
CPP

measure() {  # name flags... -- file
  local name=$1 file=$2
  shift 2
  local best_t="" best_m=""
  for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %M" -o "$work/time" "$cxx" "${flags[@]}" "$@" "$file" -o "$work/out.o"
    read -r t m <"$work/time"
    if [ -z "$best_t" ] || awk "BEGIN{exit !($t < $best_t)}"; then best_t=$t; fi
    if [ -z "$best_m" ] || [ "$m" -lt "$best_m" ]; then best_m=$m; fi
  done
  printf '%-64s %7.2f s %6d MB\n' "$name" "$best_t" "$((best_m / 1024))"
}

echo "compile time, $($cxx --version | head -1), -O2, best of $runs"
measure "Eigen alone, one conversion" "$work/eigen.cpp"
measure "<rotkit/rotkit.hpp>, one conversion" "$work/core.cpp"
measure "<rotkit/legoland.hpp>, nothing called" "$work/legoland_include.cpp"
measure "<rotkit/legoland.hpp>, estimate_by_grouping" "$work/legoland_grouping.cpp"
measure "<rotkit/legoland.hpp>, estimate_camera" "$work/legoland_camera.cpp"
if grep -rq ROTKIT_LEGOLAND_PRECOMPILED "$root/include/rotkit/legoland/"; then
  measure "precompiled mode (rotkit::legoland_precompiled), estimate_camera" "$work/legoland_camera.cpp" -DROTKIT_LEGOLAND_PRECOMPILED
fi
