#!/usr/bin/env bash
# Load benchmark: plans per second over loopback HTTP, with wrk (Debian's `wrk` package).
#
#   bash scripts/load.sh [connections=16] [seconds=20] [points=1000]
#
# Builds the release binary, starts `serve --demo` on a temp database and a free port, and
# posts one grasp request (an ellipse of `points` vertices, 6 × 3.6 cm) over and over from
# `connections` connections on 2 wrk threads. Prints wrk's report (requests/s, latency
# percentiles) and the server's own plan timings for one request.
set -euo pipefail
connections=${1:-16}
seconds=${2:-20}
points=${3:-1000}
cd "$(dirname "$0")/.."
command -v wrk >/dev/null || { echo "wrk is missing: apt-get install -y wrk" >&2; exit 1; }
cargo build --release --quiet
work=$(mktemp -d)
trap 'kill "${server:-}" 2>/dev/null || true; rm -rf "$work"' EXIT
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
./target/release/grasp-synth serve --demo --database "$work/load.db" --bind "127.0.0.1:$port" \
  --log-format json >"$work/server.log" 2>&1 &
server=$!
for _ in $(seq 100); do
  curl -fs "http://127.0.0.1:$port/readyz" >/dev/null && break
  sleep 0.2
done
python3 - "$points" >"$work/body.json" <<'PY'
import json, math, sys
n = int(sys.argv[1])
contour = [[0.03 * math.cos(2 * math.pi * k / n), 0.018 * math.sin(2 * math.pi * k / n)] for k in range(n)]
print(json.dumps({"object": {"contour": contour}, "task": "default", "top_k": 1}))
PY
cat >"$work/post.lua" <<LUA
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
local f = io.open("$work/body.json")
wrk.body = f:read("*a")
f:close()
LUA
url="http://127.0.0.1:$port/v1/hands/demo-jaw/grasps"
echo "one plan, as the server timed it (µs):"
curl -fs -H 'content-type: application/json' --data @"$work/body.json" "$url" \
  | python3 -c 'import json,sys; p=json.load(sys.stdin); print(" ", p["timings_us"], "grasps:", len(p["grasps"]), "z′:", p["stages"]["valid_points"])'
wrk -t2 -c"$connections" -d"${seconds}s" --latency -s "$work/post.lua" "$url"
# wrk prints "Non-2xx or 3xx responses: N" when any request failed.
