#!/usr/bin/env bash
# Runs one fuzz target for a number of executions, seeding its corpus from the project's own files.
# Usage: fuzz/run.sh TARGET [RUNS [SECONDS]]   (TARGET: ply obj stl urdf demo_ron skill_ron learn placements_ron
# scenario_ron; RUNS default 1000000; SECONDS, a wall-clock limit, default none). MAX_LEN in the environment: the
# longest input (default 16384). SANITIZER in the environment: cargo-fuzz's sanitizer (default address); any other
# builds into target-SANITIZER/ so that it does not rebuild the AddressSanitizer build of the other targets.
# Needs cargo-fuzz (`cargo install cargo-fuzz`) and the nightly toolchain. Crashes land in fuzz/artifacts/TARGET/,
# libFuzzer's log (run counts, coverage, final stats) in fuzz/logs/TARGET/fuzz-0.log.
set -euo pipefail
cd "$(dirname "$0")"
target=$1
runs=${2:-1000000}
seconds=${3:-0}
corpus=corpus/$target
mkdir -p "$corpus"
case $target in
    ply) cp ../fixtures/bad/meshes/*.ply "$corpus"/ ;;
    obj) cp ../fixtures/bad/meshes/*.obj ../models/objects/{square_putty,writing_board,wood_block}.obj "$corpus"/ ;;
    stl) cp ../fixtures/bad/meshes/*.stl "$corpus"/ ;;
    urdf) cp ../fixtures/bad/urdf/*.urdf ../models/robots/*.urdf "$corpus"/ ;;
    demo_ron)
        for d in ../fixtures/bad/demos/*/; do
            for f in "$d"*.ron; do [ -e "$f" ] && cp "$f" "$corpus/$(basename "$d")-$(basename "$f")"; done
        done
        cp ../models/demos/knocking/demo_00.ron "$corpus"/real-knocking.ron
        cp ../fixtures/bad/tasks/*.ron "$corpus"/ ;;
    skill_ron) cp ../fixtures/bad/skills/*.ron "$corpus"/ ;;
    placements_ron) cp ../fixtures/bad/placements/*.ron ../models/robots/placements.ron "$corpus"/ ;;
    scenario_ron) cp ../fixtures/bad/scenarios/*.ron ../fixtures/scenarios/*.ron ../fixtures/tutorial/*.ron "$corpus"/ ;;
    learn) ;;
    *) echo "unknown target $target" >&2; exit 2 ;;
esac
# Niced, one job: the machine is shared. With -jobs=1 libFuzzer writes its output to fuzz-0.log in the current
# folder, so each target runs in logs/TARGET/ (targets may run side by side); run.sh prints the log's end.
features=()
[ "$target" = scenario_ron ] && features=(--features sim)
sanitizer=${SANITIZER:-address}
build=(-O -s "$sanitizer")
[ "$sanitizer" = address ] || build+=(--target-dir "$(pwd)/target-$sanitizer")
nice -n 19 cargo +nightly fuzz build "${build[@]}" "${features[@]}" "$target"
here=$(pwd)
mkdir -p "logs/$target"
rm -f "logs/$target/fuzz-0.log"
start=$(date +%s)
status=0
(cd "logs/$target" && nice -n 19 cargo +nightly fuzz run --fuzz-dir "$here" "${build[@]}" "${features[@]}" "$target" "$here/$corpus" -- -jobs=1 \
    -runs="$runs" -max_total_time="$seconds" -max_len="${MAX_LEN:-16384}" -rss_limit_mb=2048 -timeout=20 -print_final_stats=1) || status=$?
end=$(date +%s)
tail -n 20 "logs/$target/fuzz-0.log" || true
echo "$target: exit $status after $((end - start)) s; log in fuzz/logs/$target/fuzz-0.log"
exit $status
