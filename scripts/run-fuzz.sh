#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (fuzz/CMakeLists.txt), generates the
# seeds with fuzz_make_corpus and runs each target briefly on the committed
# corpus (fuzz/corpus/<name>/) plus the generated seeds (CI calls this).
# Usage: scripts/run-fuzz.sh [--build DIR] [seconds per target, default 20] [target names...]
# FUZZ_JOBS=N: N targets at a time (default 1).
#   --build DIR: build the targets in an existing tree configured with clang and
#          -DUGV_BUILD_FUZZ=ON (scripts/run-tests.sh passes its sanitizer tree, whose
#          libraries are already instrumented) instead of configuring build-fuzz/.
#   names: mavlink_parser mavlink_signature mavlink_receive mission manifest
#          model_file mat csv map_image gamepad bag (default: all; the binary is fuzz_<name>; bag only
#          when the tree has the ROS 1 bag library)
# Prints each target's final coverage (libFuzzer `cov:` of its DONE line) and
# fails when any target crashed, hit UB or a sanitizer report, exceeded the
# per-input timeout or the memory limits. The failing input is kept as
# build-fuzz/fuzz-artifacts/<name>/crash-* (or timeout-*, oom-*, leak-*);
# replay it with build-fuzz/bin/fuzz_<name> FILE. Logs: build-fuzz/fuzz-logs/.
# FUZZ_SEED=N: libFuzzer's -seed (default: a new random seed per run). The test
# script sets it, so a CI run mutates the same way every time (a slower machine
# runs a prefix of the same sequence) and a finding there reproduces here.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${root}/build-fuzz"
configure=1
if [ "${1:-}" = --build ]; then
  [ $# -ge 2 ] || { echo "run-fuzz.sh: --build needs a directory" >&2; exit 2; }
  build="$(cd "$2" && pwd)"
  configure=0
  grep -q '^UGV_BUILD_FUZZ:BOOL=ON' "${build}/CMakeCache.txt" 2>/dev/null ||
    { echo "run-fuzz.sh: ${build} is not configured with -DUGV_BUILD_FUZZ=ON" >&2; exit 2; }
  shift 2
fi
seconds="${1:-20}"
[ $# -gt 0 ] && shift

# Largest input per target (the seeds fit well below).
declare -A max_len=([mavlink_parser]=2048 [mavlink_signature]=2048 [mavlink_receive]=4096
                    [mission]=4096 [manifest]=8192 [model_file]=16384 [mat]=16384 [csv]=4096 [bag]=32768
                    [map_image]=4096 [gamepad]=8192)

# -O1 -g1: libFuzzer's recommended optimisation; line tables are enough for reports.
if [ "${configure}" = 1 ]; then
  cmake -S "${root}" -B "${build}" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
    -DCMAKE_CXX_COMPILER=clang++ -DUGV_BUILD_FUZZ=ON -DUGV_BUILD_BENCH=OFF -DBUILD_TESTING=OFF >/dev/null
fi
all=(mavlink_parser mavlink_signature mavlink_receive mission manifest model_file mat csv map_image gamepad)
# fuzz_bag exists when the tree found ROS's bag library (fuzz/CMakeLists.txt).
if ninja -C "${build}" -t targets all | grep '^fuzz_bag:' >/dev/null; then all+=(bag); fi
if [ $# -gt 0 ]; then targets=("$@"); else targets=("${all[@]}"); fi
bins=(fuzz_make_corpus)
for name in "${targets[@]}"; do bins+=("fuzz_${name}"); done
ninja -C "${build}" -j2 "${bins[@]}"

generated="${build}/fuzz-generated"
rm -rf "${generated}"
"${build}/bin/fuzz_make_corpus" "${generated}"
# The committed seeds should be what the generator writes today.
stale=0
while IFS= read -r -d '' f; do
  rel="${f#"${generated}/"}"
  # HDF5 (v7.3) files hold modification times: never byte-identical.
  [ "${rel}" = mat/v73.mat ] && continue
  cmp -s "${f}" "${root}/fuzz/corpus/${rel}" || stale=$((stale + 1))
done < <(find "${generated}" -type f -print0)
if [ "${stale}" -gt 0 ]; then
  echo "note: ${stale} committed seed(s) differ from fuzz_make_corpus's output" \
       "(refresh: ${build}/bin/fuzz_make_corpus ${root}/fuzz/corpus)"
fi

logs="${build}/fuzz-logs"
artifacts="${build}/fuzz-artifacts"
mkdir -p "${logs}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Leaks inside third-party libraries that the targets cannot free (fuzz/lsan.supp says which).
export LSAN_OPTIONS="suppressions=${root}/fuzz/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:${LSAN_OPTIONS}}"
# One target: its run, then its summary line in ${logs}/${name}.summary and, when it
# failed, its report in ${logs}/${name}.report.
fuzz_one() {
  local name="$1" work="${build}/fuzz-work/$1" extra=() start rc=0 wall done_line cov runs first
  rm -rf "${work}" "${artifacts:?}/${name}" "${logs}/${name}.report" "${logs}/${name}.summary"
  mkdir -p "${work}" "${artifacts}/${name}"
  for dir in "${root}/fuzz/corpus/${name}" "${generated}/${name}"; do
    if [ -d "${dir}" ]; then cp "${dir}"/* "${work}/"; fi
  done
  if [ -f "${root}/fuzz/dict/${name}.dict" ]; then extra=(-dict="${root}/fuzz/dict/${name}.dict"); fi
  if [ -n "${FUZZ_SEED:-}" ]; then extra+=(-seed="${FUZZ_SEED}"); fi
  echo "== fuzz_${name}: ${seconds} s, $(ls "${work}" | wc -l) seeds"
  start=$(date +%s)
  "${build}/bin/fuzz_${name}" -max_total_time="${seconds}" -max_len="${max_len[${name}]:-4096}" \
    -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
    -artifact_prefix="${artifacts}/${name}/" "${extra[@]}" "${work}" >"${logs}/${name}.log" 2>&1 || rc=$?
  wall=$(( $(date +%s) - start ))
  done_line="$(grep -E '^#[0-9]+[[:space:]]+DONE' "${logs}/${name}.log" | tail -n 1 || true)"
  cov="$(grep -oE 'cov: [0-9]+' "${logs}/${name}.log" | tail -n 1 | grep -oE '[0-9]+' || echo '?')"
  runs="$(grep -oE '^stat::number_of_executed_units: [0-9]+' "${logs}/${name}.log" | tail -n 1 | grep -oE '[0-9]+$' || echo '?')"
  if [ "${rc}" -eq 0 ]; then
    echo "fuzz_${name}: ${done_line}"
    printf '%-18s ok      cov %6s  runs %9s  %3d s\n' "${name}" "${cov}" "${runs}" "${wall}" >"${logs}/${name}.summary"
    return 0
  fi
  # The report: from the first error line, the message and the top of its stack.
  first="$(grep -nE 'runtime error|ERROR:|ALARM:|out-of-memory|fuzz_[a-z_]+: ' "${logs}/${name}.log" \
           | head -n 1 | cut -d: -f1 || true)"
  {
    echo "fuzz_${name} FAILED (exit ${rc}) after ${wall} s; from ${logs}/${name}.log:"
    sed -n "${first:-1},+40p" "${logs}/${name}.log" | grep -vE '^(0x|MS: |Base64|artifact_prefix|SUMMARY)|\\[0-9]{3}' \
      | head -n 16 || true
    grep -E '^SUMMARY' "${logs}/${name}.log" | sort -u || true
    echo "reproducer(s): $(ls "${artifacts}/${name}" 2>/dev/null | sed "s|^|${artifacts}/${name}/|" | tr '\n' ' ')"
  } >"${logs}/${name}.report"
  printf '%-18s FAILED  cov %6s  runs %9s  %3d s  (exit %d)\n' "${name}" "${cov}" "${runs}" "${wall}" "${rc}" \
    >"${logs}/${name}.summary"
  return 1
}

# FUZZ_JOBS targets at a time (default 1; each libFuzzer run is one process on one core).
parallel="${FUZZ_JOBS:-1}"
[[ "${parallel}" =~ ^[1-9][0-9]*$ ]] || { echo "run-fuzz.sh: FUZZ_JOBS must be a positive integer, not '${parallel}'" >&2; exit 2; }
running=0
for name in "${targets[@]}"; do
  if [ "${running}" -ge "${parallel}" ]; then wait -n || true; running=$((running - 1)); fi
  fuzz_one "${name}" &
  running=$((running + 1))
done
wait || true
summary=()
failed=()
for name in "${targets[@]}"; do
  summary+=("$(cat "${logs}/${name}.summary" 2>/dev/null || printf '%-18s FAILED  (no result)' "${name}")")
  if ! grep -q ' ok ' "${logs}/${name}.summary" 2>/dev/null; then
    cat "${logs}/${name}.report" 2>/dev/null || true
    failed+=("${name}")
  fi
done

echo "== fuzz summary (${seconds} s per target; cov = libFuzzer edges covered at the end)"
printf '%s\n' "${summary[@]}"
if [ "${#failed[@]}" -gt 0 ]; then
  echo "fuzzing found problems in: ${failed[*]} (reproducers in ${artifacts}/)" >&2
  exit 1
fi
