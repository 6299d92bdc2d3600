#!/usr/bin/env bash
# Runs one fuzz target for a number of executions, seeding its corpus from the project's own files.
# Usage: fuzz/run.sh TARGET [RUNS [SECONDS]]   (TARGET: ply obj stl urdf demo_ron skill_ron learn; RUNS default
# 1000000; SECONDS, a wall-clock limit, default none)
# Needs cargo-fuzz (`cargo install cargo-fuzz`) and the nightly toolchain. Crashes land in fuzz/artifacts/TARGET/.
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
        cp ../fixtures/demos/knocking/demo_00.ron "$corpus"/real-knocking.ron
        cp ../fixtures/bad/tasks/*.ron "$corpus"/ ;;
    skill_ron) cp ../fixtures/bad/skills/*.ron "$corpus"/ ;;
    learn) ;;
    *) echo "unknown target $target" >&2; exit 2 ;;
esac
exec cargo +nightly fuzz run -O "$target" "$corpus" -- -runs="$runs" -max_total_time="$seconds" -max_len=16384 -rss_limit_mb=2048 -timeout=20 \
    -print_final_stats=1
