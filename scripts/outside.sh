#!/usr/bin/env bash
# From outside: the release binary over HTTP, a held-out real mesh seen by one camera on a
# table, the answer judged on the mesh and by physics (examples/outside.rs; OBJECT=name and
# FULL=1 as it says; HAND=three_finger for the three-finger hand).
set -euo pipefail
cd "$(dirname "$0")/.."
dir=$(mktemp -d)
cargo run --release -q --features dev-tools --example outside -- make "$dir"
./target/release/grasp-synth serve --bind 127.0.0.1:18411 --database "$dir/db.sqlite" >"$dir/log" 2>&1 &
pid=$!; trap 'kill $pid' EXIT
for _ in $(seq 50); do curl -sf localhost:18411/healthz >/dev/null && break; sleep 0.2; done
name=$(jq -r .name "$dir/hand.json")
curl -sf -X POST localhost:18411/v1/hands -H 'content-type: application/json' -d @"$dir/hand.json" >/dev/null
# In batches of 40 examples (a body of 4,000-point clouds stays under the 16 MiB limit).
split -l 40 "$dir/examples.ndjson" "$dir/batch-"
stored=0
for part in "$dir"/batch-*; do
  n=$(curl -sf -X POST "localhost:18411/v1/hands/$name/examples:batch" -H 'content-type: application/x-ndjson' --data-binary @"$part" | jq '.ids | length')
  stored=$((stored + n))
done
echo "{\"stored\":$stored}"
curl -sf -X POST "localhost:18411/v1/hands/$name/train" -H 'content-type: application/json' -d '{}' | jq -c '{version}'
curl -s -X POST "localhost:18411/v1/hands/$name/grasps" -H 'content-type: application/json' -d @"$dir/plan.json" > "$dir/answer.json"
jq -c '{grasps: (.grasps | length), points: .stages.points, mirrored: .stages.mirrored_points, ms: (.timings_us.total / 1000 | floor)}' "$dir/answer.json"
cargo run --release -q --features dev-tools --example outside -- judge "$dir"
