#!/usr/bin/env bash
# Is the suite green on a fresh clone, every time, also on a busy machine? Runs the README's test command
# (bash tools/test.sh) on fresh clones of this checkout's HEAD, each with a fresh virtual environment: IDLE runs
# in a row on the machine as it is, then LOADED runs with every core kept busy by load processes that this script
# starts and stops by PID. Prints each run's exit code, test counts and wall time, then a summary line.
#
#   bash tools/green_runs.sh [--idle 3] [--loaded 2] [PYTEST ARGS...]   e.g. -k some_test for a quick try
#
# GREEN_RUN_SECONDS bounds one run (default 5400 s); the logs are kept in the folder printed at the end.
set -euo pipefail

IDLE=3
LOADED=2
while [ $# -gt 0 ]; do
    case "$1" in
        --idle) IDLE="$2"; shift 2 ;;
        --loaded) LOADED="$2"; shift 2 ;;
        *) break ;;
    esac
done
RUN_SECONDS="${GREEN_RUN_SECONDS:-5400}"
SOURCE="$(cd "$(dirname "$0")/.." && pwd)"
HEAD="$(git -C "$SOURCE" rev-parse HEAD)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/green-runs.XXXXXX")"
LOAD_PIDS=()

stop_load() {
    local pid
    for pid in "${LOAD_PIDS[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${LOAD_PIDS[@]}"; do
        wait "$pid" 2>/dev/null || true
    done
    LOAD_PIDS=()
}

clean_up() {
    stop_load
    rm -rf "$WORK/clone" "$WORK/venv"
}
trap clean_up EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

start_load() {
    local i
    for i in $(seq "$(nproc)"); do
        python3 -c "while True: pass" &
        LOAD_PIDS+=("$!")
    done
}

RESULTS=()
run_once() {  # run_once NUMBER LABEL PYTEST-ARGS...
    local number="$1" label="$2" log="$WORK/run-$1-$2.log" code start seconds counts
    shift 2
    rm -rf "$WORK/clone" "$WORK/venv"
    git clone --quiet --no-hardlinks "$SOURCE" "$WORK/clone"
    git -C "$WORK/clone" checkout --quiet "$HEAD"
    python3 -m venv "$WORK/venv"
    start=$(date +%s.%N)
    set +e
    (
        cd "$WORK/clone"
        # shellcheck disable=SC1091
        source "$WORK/venv/bin/activate"
        exec timeout --kill-after=60 "$RUN_SECONDS" bash tools/test.sh "$@"
    ) >"$log" 2>&1
    code=$?
    set -e
    seconds=$(python3 -c "import sys, time; print(f'{time.time() - float(sys.argv[1]):.0f}')" "$start")
    # pytest's closing line, e.g. "==== 920 passed, 3 skipped in 380.12s (0:06:20) ===="
    counts=$(grep -E '(passed|failed|errors?|no tests ran|deselected).* in [0-9.]+s' "$log" | tail -1 | sed -E 's/^=+ //; s/ =+$//')
    [ -n "$counts" ] || counts="no pytest summary (see the log)"
    echo "run $number ($label): exit $code, $counts, wall ${seconds} s, log $log"
    RESULTS+=("$label:$code")
    rm -rf "$WORK/clone" "$WORK/venv"
}

echo "green runs of $HEAD: $IDLE idle, $LOADED with $(nproc) busy cores; logs in $WORK"
n=0
for _ in $(seq "$IDLE"); do
    n=$((n + 1))
    run_once "$n" idle "$@"
done
if [ "$LOADED" -gt 0 ]; then
    start_load
    echo "load: $(nproc) busy processes, PIDs ${LOAD_PIDS[*]}"
    for _ in $(seq "$LOADED"); do
        n=$((n + 1))
        run_once "$n" loaded "$@"
    done
    stop_load
fi

green_idle=0; green_loaded=0
for result in "${RESULTS[@]}"; do
    case "$result" in
        idle:0) green_idle=$((green_idle + 1)) ;;
        loaded:0) green_loaded=$((green_loaded + 1)) ;;
    esac
done
total=$((green_idle + green_loaded))
echo "summary: $total of $n runs green (idle $green_idle/$IDLE, loaded $green_loaded/$LOADED) of $HEAD; logs in $WORK"
[ "$total" -eq "$n" ]
