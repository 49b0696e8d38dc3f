#!/usr/bin/env bash
# rotkit's developer entry point: the README's two commands and CI call it.
#
#   tools/dev.sh demo           build and run the main job: the rotkit-legoland demo
#   tools/dev.sh test           build everything and run the whole test suite (CTest),
#                               then `pip install .` into build/python/venv and pytest
#   tools/dev.sh sanitize       the test suite under AddressSanitizer + UBSan (clang)
#   tools/dev.sh bench [ARGS]   build and run every benchmark (ARGS go to each)
#   tools/dev.sh bench-smoke    run every benchmark once, briefly (CI)
#   tools/dev.sh fuzz [SECONDS] build the libFuzzer targets with clang, run each
#                               for SECONDS (default 30), as many at once as cores
#   tools/dev.sh docs [ARGS]    redraw docs/figures/ from fresh runs of the programs
#                               (tools/docs_figures.py; ROTKIT_YUD, ROTKIT_ECD: the
#                               datasets, default ../shared/datasets/{yud,ecd}-train)
#
# Each command first installs the Debian packages it needs when they are
# missing (apt-get, as root or through sudo). Build trees go to build/<kind>.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=$(nproc 2>/dev/null || echo 2)

base_packages=(cmake ninja-build g++ libeigen3-dev catch2 libbenchmark-dev
               libopencv-dev nlohmann-json3-dev libcli11-dev libexif-dev pkg-config)
python_packages=(python3 python3-venv python3-dev)
fuzz_packages=(clang libclang-rt-14-dev)

need() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "rotkit: installing missing Debian packages: ${missing[*]}" >&2
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "rotkit: need root or sudo to install ${missing[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}

configure() {
  local dir=$1
  shift
  cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
}

# The sanitizer tree, shared by `sanitize` and `fuzz`: clang (libFuzzer is
# clang's; its ASan build of the suite also compiles in 2/3 of GCC's time,
# and a second compiler checks the warnings), -O2 -g1: line tables for the
# reports (full -g doubles the compile time); -O2 compiles as fast as -O1
# under the sanitizers (legoland's grouping.cpp: 27.6 s against 26.4 s) and
# runs the suite's heaviest tests in half the time (the structureless sets:
# 15 s against 24 s). What only tests the build
# (each header alone) or is not run by the tests (benchmarks, the YUD
# evaluation) is built in `test`.
configure_sanitize() {
  configure "$root/build/sanitize" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DROTKIT_SANITIZE=ON -DROTKIT_BUILD_FUZZERS=ON \
    -DROTKIT_BUILD_BENCHMARKS=OFF -DROTKIT_BUILD_HEADER_TESTS=OFF -DROTKIT_BUILD_YUD_EVAL=OFF
}

# `pip install .` into the venv $1 (the extension's build tree,
# build/python/<wheel tag>, is kept between runs), linking the release
# tree's precompiled legoland when it is there (python/CMakeLists.txt,
# ROTKIT_PYTHON_LEGOLAND_LIBRARY).
pip_install_rotkit() {
  local library="$root/build/release/librotkit_legoland_precompiled.a" defines=()
  [ -f "$library" ] && defines=(-C "cmake.define.ROTKIT_PYTHON_LEGOLAND_LIBRARY=$library")
  "$1/bin/python" -m pip install -q --disable-pip-version-check --no-build-isolation "${defines[@]}" "$root"
}

# The Python package: a virtual environment under build/ with the pinned
# build and test requirements from PyPI, and rotkit installed into it.
python_env() {
  need "${python_packages[@]}"
  local venv="$root/build/python/venv"
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  "$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$root/tests/python/requirements.txt"
  pip_install_rotkit "$venv"
  python="$venv/bin/python"
}

cmd=${1:-}
[ $# -gt 0 ] && shift
case "$cmd" in
  demo)
    need "${base_packages[@]}"
    configure "$root/build/release"
    cmake --build "$root/build/release" -j "$jobs" --target rotkit-legoland
    "$root/build/release/examples/rotkit-legoland" --demo "$@"
    ;;
  test)
    need "${base_packages[@]}"
    configure "$root/build/release"
    cmake --build "$root/build/release" -j "$jobs"
    ctest --test-dir "$root/build/release" --output-on-failure -j "$jobs"
    python_env
    (cd "$root/tests/python" && ROTKIT_LEGOLAND="$root/build/release/examples/rotkit-legoland" \
      ROTKIT_BUILD="$root/build/release" "$python" -m pytest -q -W error)
    ;;
  sanitize)
    need "${base_packages[@]}" "${fuzz_packages[@]}"
    configure_sanitize
    cmake --build "$root/build/sanitize" -j "$jobs"
    # The packaging tests build consumers without sanitizers; they ran in `test`.
    # tests/lsan.supp: a leak inside OpenCV's EdgeDrawing, and nothing of rotkit's
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      LSAN_OPTIONS=suppressions="$root/tests/lsan.supp" \
      ctest --test-dir "$root/build/sanitize" --output-on-failure -j "$jobs" -LE packaging
    ;;
  docs)
    need "${base_packages[@]}" "${python_packages[@]}"
    configure "$root/build/release"
    cmake --build "$root/build/release" -j "$jobs" --target rotkit-legoland rotkit-yud-eval \
      bench_representations bench_legoland bench_detection
    # a venv of its own with the tests' pinned requirements (matplotlib among them)
    docs_venv="$root/build/docs/venv"
    [ -x "$docs_venv/bin/python" ] || python3 -m venv "$docs_venv"
    "$docs_venv/bin/python" -m pip install -q --disable-pip-version-check -r "$root/tests/python/requirements.txt"
    pip_install_rotkit "$docs_venv"
    "$docs_venv/bin/python" "$root/tools/docs_figures.py" --build "$root/build/release" \
      --yud "${ROTKIT_YUD:-$root/../shared/datasets/yud-train}" --ecd "${ROTKIT_ECD:-$root/../shared/datasets/ecd-train}" \
      --out "$root/docs/figures" "$@"
    ;;
  bench | bench-smoke)
    need "${base_packages[@]}"
    configure "$root/build/release"
    cmake --build "$root/build/release" -j "$jobs"
    args=("$@")
    [ "$cmd" = bench-smoke ] && args=(--benchmark_min_time=0.001 "$@")
    for b in "$root"/build/release/bench/bench_*; do
      [ -x "$b" ] || continue
      echo "== $(basename "$b")"
      "$b" "${args[@]}"
    done
    python_env
    echo "== bench_python.py"
    if [ "$cmd" = bench-smoke ]; then "$python" "$root/bench/bench_python.py" --quick; else "$python" "$root/bench/bench_python.py"; fi
    ;;
  fuzz)
    need "${base_packages[@]}" "${fuzz_packages[@]}"
    seconds=${1:-30}
    configure_sanitize
    cmake --build "$root/build/sanitize" -j "$jobs" --target fuzz_segments_file fuzz_rotation fuzz_estimators fuzz_legoland
    "$root/tests/fuzz/run_fuzzers.sh" "$root/build/sanitize/tests/fuzz" "$root/tests/fuzz/corpus" "$seconds" "$jobs"
    ;;
  *)
    sed -n '2,17p' "$0" >&2
    exit 2
    ;;
esac
