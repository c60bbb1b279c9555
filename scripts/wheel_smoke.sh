#!/usr/bin/env bash
# Wheel smoke test: build the wheel from this checkout, install it (with its dependencies from the registry) into a
# fresh venv outside the checkout, and run the shipped scenes, models and configs from a folder outside it too:
# nothing may depend on the checkout's paths. Exits non-zero on the first failure, saying which step failed.
# Usage: scripts/wheel_smoke.sh [PYTHON]   (default: python3; .ci/run calls it after the tests)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
python="${1:-python3}"
work="$(mktemp -d /tmp/hpt4m-wheel-smoke.XXXXXX)"
serve_pid=""
t0=$SECONDS

cleanup() {
    if [ -n "$serve_pid" ] && kill -0 "$serve_pid" 2>/dev/null; then kill -9 "$serve_pid" 2>/dev/null || true; fi
    rm -rf "$work"
}
trap cleanup EXIT

step=""
fail() { echo "wheel smoke: FAILED at: $step${1:+ ($1)}" >&2; exit 1; }
run() {  # run STEP-NAME CMD...: the command's output goes to a log, shown when it fails
    step="$1"; shift
    echo "wheel smoke: $step"
    if ! "$@" >"$work/step.log" 2>&1; then
        tail -n 40 "$work/step.log" >&2
        fail
    fi
}

# from a copy of the checkout's files (tracked, and untracked but not ignored): setuptools builds in the source
# folder, and a stale build/ left there by an earlier build would put modules since deleted into the wheel
mkdir "$work/src"
(cd "$repo" && git ls-files -z --cached --others --exclude-standard | xargs -0 tar -cf - --ignore-failed-read) \
    | tar -xf - -C "$work/src"
run "build the wheel" "$python" -m pip wheel -q --no-deps -w "$work/dist" "$work/src"
wheel="$(ls "$work"/dist/hpt4m-*.whl)"
run "create a fresh venv" "$python" -m venv "$work/venv"
run "install $(basename "$wheel") with its dependencies" "$work/venv/bin/python" -m pip install -q "$wheel"
hpt4m="$work/venv/bin/hpt4m"
mkdir "$work/run"
cd "$work/run"  # outside the checkout: the shipped files must come from the installed package

run "hpt4m config" "$hpt4m" config
grep -q "^server:" "$work/step.log" || fail "no server section in the printed config"
scenes="$("$work/venv/bin/python" -c 'from hpt4m.sim.scene import scene_names; print(" ".join(scene_names()))')"
[ -n "$scenes" ] || { step="list the shipped scenes"; fail "none found"; }
for scene in $scenes; do
    run "hpt4m info synthetic:$scene" "$hpt4m" info "synthetic:$scene"
done

run "hpt4m process synthetic:two-balls --frames 30" "$hpt4m" process synthetic:two-balls --frames 30 --out "$work/run/two-balls"
[ -f "$work/run/two-balls/summary.json" ] || fail "no summary.json"

printf 'ooi:\n  classifier: onnx\n  model: static/models/ooi.onnx\n  search_mode: sync\n' > onnx.yaml
run "process with the shipped ONNX classifier" "$hpt4m" --config onnx.yaml process synthetic:search-room --frames 12 --out "$work/run/onnx"
[ -f "$work/run/onnx/summary.json" ] || fail "no summary.json"

printf 'tracker:\n  kind: face\n' > face.yaml
run "process with tracker.kind: face (the shipped face models)" "$hpt4m" --config face.yaml process synthetic:face-sweep --frames 8 --out "$work/run/face"
[ -f "$work/run/face/summary.json" ] || fail "no summary.json"

step="hpt4m serve"
echo "wheel smoke: $step"
port="$("$work/venv/bin/python" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
# a background job of a script starts with SIGINT ignored: give it back its default, so Ctrl-C reaches serve
"$work/venv/bin/python" -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execv(sys.argv[1], sys.argv[1:])' \
    "$hpt4m" serve --port "$port" >"$work/serve.log" 2>&1 &
serve_pid=$!
for _ in $(seq 1 120); do  # the page answers, and serve says it is up (Ctrl-C before that interrupts its start)
    curl -sf "http://127.0.0.1:$port/" >/dev/null && grep -q "(Ctrl-C to stop)" "$work/serve.log" && break
    kill -0 "$serve_pid" 2>/dev/null || { cat "$work/serve.log" >&2; fail "the server exited"; }
    sleep 0.5
done
curl -sf "http://127.0.0.1:$port/" >/dev/null || { cat "$work/serve.log" >&2; fail "no answer on port $port in 60 s"; }
grep -q "(Ctrl-C to stop)" "$work/serve.log" || { cat "$work/serve.log" >&2; fail "not up in 60 s"; }
kill -INT "$serve_pid"
for _ in $(seq 1 40); do kill -0 "$serve_pid" 2>/dev/null || break; sleep 0.5; done
if kill -0 "$serve_pid" 2>/dev/null; then cat "$work/serve.log" >&2; fail "still running 20 s after Ctrl-C"; fi
code=0; wait "$serve_pid" || code=$?
serve_pid=""
[ "$code" = 0 ] || { cat "$work/serve.log" >&2; fail "exit status $code after Ctrl-C"; }
grep -q "hpt4m serve: stopping" "$work/serve.log" || { cat "$work/serve.log" >&2; fail "no clean stop"; }

echo "wheel smoke: passed in $((SECONDS - t0)) s"
