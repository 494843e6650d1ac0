#!/usr/bin/env bash
# Writes the seed corpora of the fuzz targets (tests/fuzz/<target>/seed-*):
# well-formed inputs each target starts from. protoc encodes the protobuf
# seeds from text format. Findings are added beside them as crash-*, etc.
set -euo pipefail
cd "$(dirname "$0")"
proto=../../proto
enc() { protoc --proto_path="$proto" --encode="gamatr.msg.$1" gamatr.proto; }
mkdir -p envelope_fuzz trajectory_fuzz weights_fuzz eval_fuzz config_fuzz

seg='run: "r" worker: 0 agent: 1 policy_version: 3 iteration: 2 episode: 0
step_begin: 0 num_steps: 1 num_envs: 1 num_gus: 1 obs_dim: 1 env_ids: 0
obs: 0.5 vel: 0 vel: 0.1 vel: -0.1 pairing: "\001" allowed: "\001"
count_lo: "\001\000" count_hi: "\001\000" power: "\000" bandwidth: "\001"
logp: -1.5 reward: 2.0 mean_rate: 3.0 std_rate: 0.0 done: "\000"
final: true final_obs: 0.25 start_id: 7'
weights='run: "r" version: 4 agent: 0
tensors { name: "in_norm.weight" shape: 24 data: [1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1] }
tensors { name: "log_std" shape: 3 data: [-0.5, -0.5, -0.5] }'
pairing='run: "r" worker: 0 episode: 1 step: 5 agent: 0 policy_version: 2
envs { env_id: 0 order_pos: 0 gus: [0, 3] x: 1 y: 2 z: 30 } start_id: 9 round: 0'
metric='source: "learner" name: "iterations" step: 3 wall_time: 1.5e9 value: 3
labels { key: "run" value: "r" }'
# Topics in the table's order (gamatr-bus topics).
i=0
body=$(mktemp)
trap 'rm -f "$body"' EXIT
for t in $(../../build/bin/gamatr-bus topics | awk '{ print $3 }'); do
  case $t in
    gamatr.msg.TrajectorySegment) echo "$seg" | enc TrajectorySegment > "$body" ;;
    gamatr.msg.PolicyWeights) echo "$weights" | enc PolicyWeights > "$body" ;;
    gamatr.msg.PairingBroadcast) echo "$pairing" | enc PairingBroadcast > "$body" ;;
    gamatr.msg.Metric) echo "$metric" | enc Metric > "$body" ;;
    *) : > "$body"; echo "make_seeds: $t seeded with an empty payload" ;;
  esac
  { printf "\\x$(printf %02x $i)\\x00"; cat "$body"; } > "envelope_fuzz/seed-$i"
  i=$((i + 1))
done
{ printf '\x00\x00\x00\x00'; echo "$seg" | enc TrajectorySegment; } > trajectory_fuzz/seed-1
{ printf '\x07\x03\x07\x0f'; echo "$seg" | enc TrajectorySegment; } > trajectory_fuzz/seed-2
{ printf '\x01'; echo "$weights" | enc PolicyWeights; } > weights_fuzz/seed-1
{ printf '\x00'; echo "$weights" | enc PolicyWeights; } > weights_fuzz/seed-2
echo '{"uavs":[[0,0,100]],"gus":[[0,0]],"pairing":[[0]],"power_option":[2],"bandwidth_option":[2]}' > eval_fuzz/seed-1
echo '{"uavs":[[0,0,10],[50,50,20]],"gus":[[0,0],[10,5],[60,40]],"pairing":[[0,1],[2]],"power_option":[3,4],"bandwidth_option":[4,1],"random_power":[[0.5,0.25],[0.9]],"random_bandwidth":[[1.0,0.1],[0.3]],"params":{"lambda":0.5,"reward":"system"}}' > eval_fuzz/seed-2
printf 'scenario: paper-3x9\nseed: 7\nenv:\n  T_max: 50\n  lambda: 0.3\ntrain:\n  algo: hatrpo\n' > config_fuzz/seed-1
printf 'env: {reward: system, random_order: true}\n\0T_max=20\ntrain.envs=2\nM=3\n' > config_fuzz/seed-2
