#!/usr/bin/env bash
# The bad-input corpus: one table of malformed, absurd or hostile inputs to
# every tool and service. Each case must exit 2, within 30 s and without a
# signal, with an error message that holds the expected text (the field it
# names). A line per failure, then "N passed, M failed".
set -u
BIN=$(cd "${GAMATR_BIN:?}" && pwd)
HERE=$(cd "$(dirname "$0")" && pwd)
W=$(mktemp -d /tmp/gamatr-bad-XXXX)
trap 'rm -rf "$W"' EXIT
tiny=(--set T_max=10 --set train.actor_hidden=8 --set train.critic_hidden=8 --set train.embed=4)
small=(--set train.actor_hidden=8 --set train.critic_hidden=8 --set train.embed=4)

# Fixtures: config files, checkpoints of another scenario and algorithm, a
# truncated one, a file where a directory should be.
: > "$W/empty.yaml"
head -c 4096 /dev/urandom > "$W/binary.yaml"
printf 'env:\n  T_max: [1, 2]\n' > "$W/list.yaml"
printf 'env:\n  T_max: ten\n' > "$W/word.yaml"
printf 'colour: blue\n' > "$W/unknown-top.yaml"
printf 'env:\n  altitude: 3\n' > "$W/unknown-env.yaml"
printf 'train:\n  envs: -4\n' > "$W/neg-envs.yaml"
printf 'env: [1, 2]\n' > "$W/section-list.yaml"
printf 'env:\n  T_max: 10\n  T_max: 20\n' > "$W/dup.yaml"
printf 'env: {T_max: 10\n' > "$W/unclosed.yaml"
"$BIN/gamatr-train" --envs 1 "${tiny[@]}" --algo ippo --iterations 1 --csv "$W/a.csv" \
  --checkpoint "$W/ippo.pt" > /dev/null 2>&1 || echo "fixture: ippo checkpoint failed"
"$BIN/gamatr-train" --scenario paper-3x9 --envs 1 --set T_max=10 --set train.actor_hidden=8 \
  --set train.critic_hidden=8 --set train.embed=4 --algo hatrpo --iterations 1 \
  --csv "$W/b.csv" --checkpoint "$W/3x9.pt" > /dev/null 2>&1 || echo "fixture: 3x9 checkpoint failed"
head -c 2000 "$W/ippo.pt" > "$W/truncated.pt"
head -c 2000 /dev/urandom > "$W/random.pt"
: > "$W/zero.pt"
touch "$W/file"
mkdir -p "$W/dir.csv"
mkdir -p "$W/badgrid/runs/paper-2x8/matr/s1"
printf 'iteration,reward_uav1\n1,oops\n' > "$W/badgrid/runs/paper-2x8/matr/s1/train.csv"
mkdir -p "$W/badepisodes/runs/paper-2x8/matr/s1"
printf 'iteration,reward_uav1,iteration_episodes\n1,5,nan\n' > "$W/badepisodes/runs/paper-2x8/matr/s1/train.csv"

# name | expected text | tool and arguments ($W, $BIN and ${tiny[@]} expand).
cases=$(cat <<'CASES'
train T_max 0 | T_max: must be >= 1 | gamatr-train ${tiny[@]} --set T_max=0
train M > N | N: must be >= M | gamatr-train ${tiny[@]} --set M=9
train M 0 | M: | gamatr-train ${tiny[@]} --set M=0
train N negative | N: | gamatr-train ${tiny[@]} --set N=-3
train lambda nan | lambda: expected a finite number | gamatr-train ${tiny[@]} --set lambda=nan
train power inf | P_total_dBm: expected a finite number | gamatr-train ${tiny[@]} --set P_total_dBm=inf
train bandwidth negative | B_total_Hz: | gamatr-train ${tiny[@]} --set B_total_Hz=-1
train speed word | v_uav_max: | gamatr-train ${tiny[@]} --set v_uav_max=fast
train unknown env key | altitude: unknown key | gamatr-train ${tiny[@]} --set altitude=3
train unknown train key | foo | gamatr-train ${tiny[@]} --set train.foo=1
train envs 1e9 | envs: must be in [1, 65536] | gamatr-train ${tiny[@]} --set train.envs=1000000000
train --envs 1e9 | envs: must be in [1, 65536] | gamatr-train ${tiny[@]} --envs 1000000000
train envs 0 | envs: must be in [1, 65536] | gamatr-train ${tiny[@]} --set train.envs=0
train gamma 1 | gamma: must be in [0, 1) | gamatr-train ${tiny[@]} --set train.gamma=1
train kl inf | kl_threshold: expected a finite number | gamatr-train ${tiny[@]} --set train.kl_threshold=inf
train kl 0 | kl_threshold: must be > 0 | gamatr-train ${tiny[@]} --set train.kl_threshold=0
train ls rescale 1 | ls_kl_rescale: must be in [0, 1) (0: off) | gamatr-train ${tiny[@]} --set train.ls_kl_rescale=1
train lr negative | critic_lr: must be > 0 | gamatr-train ${tiny[@]} --set train.critic_lr=-0.1
train threads 0 | threads: must be >= 1 | gamatr-train ${tiny[@]} --set train.threads=0
train hidden 0 | actor_hidden: must be >= 1 | gamatr-train ${tiny[@]} --set train.actor_hidden=0
train trust region | trust_region: must be kl or penalty | gamatr-train ${tiny[@]} --set train.trust_region=box
train rollout 7 | rollout_steps: must divide T_max (10), got 7 | gamatr-train ${tiny[@]} --set train.rollout_steps=7
train reward | reward: must be paper or system | gamatr-train ${tiny[@]} --set reward=selfish
train random_order | random_order: | gamatr-train ${tiny[@]} --set random_order=maybe
train vel_pool | vel_pool: | gamatr-train ${tiny[@]} --set train.vel_pool=maybe
train gu_set | gu_set: must be in [0, 65536] | gamatr-train ${tiny[@]} --set train.gu_set=-1
train imitate | imitate: policy: unknown 'oracle' | gamatr-train ${tiny[@]} --set train.imitate=oracle
train algo | algo: unknown 'mappo' | gamatr-train ${tiny[@]} --algo mappo
train scenario | paper-9x9 | gamatr-train ${tiny[@]} --scenario paper-9x9
train --set no = | expected KEY=VALUE | gamatr-train ${tiny[@]} --set T_max
train iterations 0 | --iterations: must be >= 1 | gamatr-train ${tiny[@]} --iterations 0
train config empty | empty config file | gamatr-train ${small[@]} --config $W/empty.yaml
train config binary | binary.yaml | gamatr-train ${small[@]} --config $W/binary.yaml
train config list value | env.T_max: must be a scalar | gamatr-train ${small[@]} --config $W/list.yaml
train config word value | T_max: | gamatr-train ${small[@]} --config $W/word.yaml
train config unknown top | colour | gamatr-train ${small[@]} --config $W/unknown-top.yaml
train config unknown env key | altitude | gamatr-train ${small[@]} --config $W/unknown-env.yaml
train config negative envs | envs: must be in [1, 65536] | gamatr-train ${small[@]} --config $W/neg-envs.yaml
train config section list | env | gamatr-train ${small[@]} --config $W/section-list.yaml
train config duplicate key | T_max | gamatr-train ${small[@]} --config $W/dup.yaml
train config unclosed | unclosed.yaml | gamatr-train ${small[@]} --config $W/unclosed.yaml
train config missing | cannot open config file | gamatr-train ${small[@]} --config $W/nothing.yaml
train resume other algo | checkpoint is for algo 'ippo', not 'hatrpo' | gamatr-train ${tiny[@]} --algo hatrpo --resume $W/ippo.pt --csv $W/c.csv
train resume other scenario | checkpoint is for another scenario | gamatr-train ${tiny[@]} --algo hatrpo --resume $W/3x9.pt --csv $W/c.csv
train resume truncated | --resume: | gamatr-train ${tiny[@]} --algo ippo --resume $W/truncated.pt --csv $W/c.csv
train resume random bytes | --resume: | gamatr-train ${tiny[@]} --algo ippo --resume $W/random.pt --csv $W/c.csv
train resume empty | --resume: $W/zero.pt is empty | gamatr-train ${tiny[@]} --algo ippo --resume $W/zero.pt
train resume missing | --resume: $W/none.pt: no such file | gamatr-train ${tiny[@]} --resume $W/none.pt
train against truncated | --against: | gamatr-train ${tiny[@]} --best-response 1 --against $W/truncated.pt
train against other scenario | another scenario | gamatr-train ${tiny[@]} --algo hatrpo --best-response 1 --against $W/3x9.pt
train csv under a file | --csv: $W/file/x.csv: directory $W/file does not exist | gamatr-train ${tiny[@]} --csv $W/file/x.csv
train csv is a directory | --csv: $W/dir.csv is a directory | gamatr-train ${tiny[@]} --csv $W/dir.csv
train checkpoint unwritable | --checkpoint: | gamatr-train ${tiny[@]} --csv $W/d.csv --checkpoint /proc/1/x.pt
train trace unwritable | --trace: | gamatr-train ${tiny[@]} --csv $W/d.csv --trace $W/file/t.csv
train br uav | --best-response: must be a UAV in 1..2 (got 0) | gamatr-train ${tiny[@]} --best-response 0 --against greedy
env eval empty | input: not valid JSON | gamatr-env eval < /dev/null
env eval binary | input: not valid JSON | gamatr-env eval < $W/binary.yaml
env eval reward | reward: must be paper or system | gamatr-env eval <<< '{"params": {"reward": "x"}, "uavs": [[0,0,100]], "gus": [[0,0]], "pairing": [[0]], "power_option": [2], "bandwidth_option": [2]}'
env eval pairing shape | pairing | gamatr-env eval <<< '{"uavs": [[0,0,100]], "gus": [[0,0]], "pairing": [[0, 1, 2]], "power_option": [2], "bandwidth_option": [2]}'
env eval nan position | uavs | gamatr-env eval <<< '{"uavs": [[0,0,"x"]], "gus": [[0,0]], "pairing": [[0]], "power_option": [2], "bandwidth_option": [2]}'
env rollout envs negative | --envs: must be in [1, 65536] | gamatr-env rollout --envs -1
env rollout policy | policy: unknown 'foo' | gamatr-env rollout --policy foo
env rollout episodes 0 | episodes: must be >= 1 | gamatr-env rollout --episodes 0
env bench envs 1e9 | --envs: must be in [1, 65536] | gamatr-env bench --envs 1000000000
env bench T_max 0 | T_max: must be >= 1 | gamatr-env bench --set T_max=0
experiment seeds | --seeds: bad range '5-1' | gamatr-experiment run --seeds 5-1 --out $W/g
experiment seed negative | --seeds: bad seed '-3' | gamatr-experiment run --seeds 1,-3 --out $W/g
experiment seed overflow | --seeds: bad seed '99999999999999999999' | gamatr-experiment run --seeds 99999999999999999999 --out $W/g
experiment algos | --algos: unknown 'mappo' | gamatr-experiment run --algos mappo --out $W/g
experiment episodes 0 | --episodes: must be >= 1 | gamatr-experiment run --episodes 0 --out $W/g
experiment report no grid | not found | gamatr-experiment report $W/nothing
experiment report binary grid | not a grid file | gamatr-experiment report $W/bingrid
learner T_max 0 | T_max: must be >= 1 | gamatr-learner --set T_max=0
learner min workers | min_workers: must be >= 1 | gamatr-learner --min-workers 0
learner recorders | recorders: must be in [0, 64] | gamatr-learner --recorders 65
learner recorder wait | recorder_wait: must be in (0, 3600] s | gamatr-learner --recorders 1 --recorder-wait 0
learner write errors | --write-errors: maybe not in {continue,stop} | gamatr-learner --write-errors maybe
learner checkpoint unwritable | --checkpoint: | gamatr-learner --checkpoint /proc/1/x.pt --iterations 1
learner checkpoint truncated | not a readable checkpoint | gamatr-learner --checkpoint $W/truncated-copy.pt --iterations 1 --domain 229
learner checkpoint other scenario | another scenario | gamatr-learner --algo hatrpo --checkpoint $W/3x9-copy.pt --iterations 1 --domain 229
learner csv under a file | --csv: | gamatr-learner --csv $W/file/l.csv --iterations 1
learner config binary | binary.yaml | gamatr-learner --config $W/binary.yaml
sim envs 0 | envs: must be in [1, 65536] | gamatr-sim --envs 0
sim envs 1e9 | envs: must be in [1, 65536] | gamatr-sim --envs 1000000000
monitor db under a file | cannot open database | gamatr-monitor record --db $W/file/m.db
monitor report empty db | no learner curves | gamatr-monitor report --db $W/empty.db --out $W/r
monitor import no grid | --grid: | gamatr-monitor import --grid $W/nothing --db $W/i.db
monitor import bad cell | train.csv:2: reward_uav1 'oops' is not a number | gamatr-monitor import --grid $W/badgrid --db $W/i.db
monitor import bad episodes | train.csv:2: iteration_episodes 'nan' is not a number >= 0 | gamatr-monitor import --grid $W/badepisodes --db $W/e.db
bus unknown topic | topic: unknown 'nosuchtopic' | gamatr-bus echo nosuchtopic
bus publish bad text | --text: not a gamatr.msg.TrajectorySegment | gamatr-bus publish trajectory --text 'no such field: 1'
bus domain | domain | gamatr-bus echo pairing --domain 999 --timeout 1
launch scenario | --scenario: unknown preset 'paper-9x9' | gamatr-launch --scenario paper-9x9
launch max restarts | --max-restarts: must be a number | gamatr-launch --max-restarts x
launch healthy after | --healthy-after: must be a whole number of seconds >= 1 | gamatr-launch --healthy-after 0
launch unknown flag | unknown argument '--colour' | gamatr-launch --colour blue
launch resume | --resume: | gamatr-launch --resume $W/file
train unknown flag | not expected: blue --colour | gamatr-train --colour blue
train flag value | Could not convert: --iterations = ten | gamatr-train --iterations ten
train envs zero | --envs: must be >= 1 | gamatr-train --envs 0
train checkpoint every | --checkpoint-every: must be >= 1 | gamatr-train --checkpoint-every 0
env unknown flag | not expected: --colour | gamatr-env rollout --colour
env flag value | Could not convert: --episodes = x | gamatr-env rollout --episodes x
experiment no subcommand | A subcommand is required | gamatr-experiment
experiment unknown flag | not expected: --colour | gamatr-experiment run --out $W/g --colour
bus unknown flag | not expected: --colour | gamatr-bus topics --colour
sim unknown flag | not expected: --colour | gamatr-sim --colour
sim flag value | Could not convert: --envs = 4x | gamatr-sim --envs 4x
learner unknown flag | not expected: --colour | gamatr-learner --colour
learner flag value | Could not convert: --iterations = 1.5 | gamatr-learner --iterations 1.5
monitor unknown flag | not expected: --colour | gamatr-monitor record --db $W/m.db --colour
monitor flag value | --http-port: Value abc not in range | gamatr-monitor record --db $W/m.db --http-port abc
monitor http port range | --http-port: Value 70000 not in range 0 to 65535 | gamatr-monitor record --db $W/m.db --http-port 70000
sim domain env | --domain: Value abc not in range 0 to 230 | GAMATR_DOMAIN=abc gamatr-sim --envs 2
bus domain env | --domain: Value 400 not in range 0 to 230 | GAMATR_DOMAIN=400 gamatr-bus echo pairing --timeout 1
experiment grid file integer | grid.txt: episodes: expected an integer, got '12x' | gamatr-experiment report $W/intgrid
bag info text file | binary.yaml: not a bag (not an SQLite file) | gamatr-bus info $W/binary.yaml
bag info other database | other.db: not a bag (no metadata table | gamatr-bus info $W/other.db
bag info missing | nothing.bag: no such bag | gamatr-bus info $W/nothing.bag
bag info empty dir | not a bag (a directory with no .db3 part files) | gamatr-bus info $W/dir.csv
bag play text file | not a bag (not an SQLite file) | gamatr-bus play $W/binary.yaml --rate 0
bag play rate | --rate / --loops / --wait-readers: rate: must be >= 0 | gamatr-bus play $W/empty.bag --rate -1
bag play topic not recorded | topics: 'trace' is not in the bag | gamatr-bus play $W/empty.bag --topics trace --rate 0
bag record no topics | --topics / --all: give exactly one | gamatr-bus record --out $W/r.bag
bag record unknown topic | --topics: unknown topic 'nosuch' | gamatr-bus record --out $W/r.bag --topics nosuch
bag record exists | bag: $W/file exists already | gamatr-bus record --out $W/file --all --duration 1
bag record compress | --compress: 'lz4' (zstd or none) | gamatr-bus record --out $W/r.bag --all --compress lz4
bag record level | zstd_level: must be in 0..19 (got 42) | gamatr-bus record --out $W/r.bag --all --compress zstd --zstd-level 42
bag record max size | --max-size: needs --split | gamatr-bus record --out $W/r.bag --all --max-size 10
bag record small part | max_bytes: must be 0 (one file) or >= 1 MiB | gamatr-bus record --out $W/r.bag --all --split --max-size 0.5
learner replay missing | nothing.bag: no such bag | gamatr-learner --replay $W/nothing.bag
learner replay not a bag | not a bag (not an SQLite file) | gamatr-learner --replay $W/binary.yaml
learner replay no control | replay: the bag has no ASSIGN control | gamatr-learner --replay $W/empty.bag
learner replay algo | algo: | gamatr-learner --replay $W/empty.bag --algo nosuch
CASES
)
mkdir -p "$W/intgrid"; printf 'scenarios=paper-2x8\nalgos=hatrpo\nseeds=1\nepisodes=12x\n' > "$W/intgrid/grid.txt"
head -c 3000 /dev/urandom > "$W/bingrid.txt"; mkdir -p "$W/bingrid"; cp "$W/bingrid.txt" "$W/bingrid/grid.txt"
cp "$W/truncated.pt" "$W/truncated-copy.pt"; cp "$W/3x9.pt" "$W/3x9-copy.pt"
: > "$W/empty.db"
sqlite3 "$W/other.db" "create table t(x)"
# A bag with metrics only, no rows (a recorder that saw nothing).
GAMATR_BIN=$BIN "$BIN/gamatr-bus" record --out "$W/empty.bag" --topics metrics --duration 0.2 \
  --domain 229 --prefix badinput$$ --quiet > /dev/null 2>&1 || echo "fixture: empty bag failed"

pass=0 fails=0 n=0
while IFS= read -r line; do
  [[ -z $line ]] && continue
  name=${line%% | *}; rest=${line#* | }
  want=${rest%% | *}; cmdline=${rest#* | }
  want=$(eval "printf '%s' \"$want\"")
  n=$((n + 1))
  # Leading NAME=VALUE words are the command's environment.
  vars=(GAMATR_BIN="$BIN")
  while [[ ${cmdline%% *} == *=* ]]; do vars+=("${cmdline%% *}"); cmdline=${cmdline#* }; done
  tool=${cmdline%% *}
  if [[ $tool == gamatr-launch ]]; then exe="$HERE/../deploy/gamatr-launch"; else exe="$BIN/$tool"; fi
  err=$(cd "$W" && eval "env ${vars[*]@Q} timeout 30 \"$exe\" ${cmdline#"$tool"}" 2>&1 >/dev/null); code=$?
  if ((code == 124)); then
    echo "FAIL: $name: hung (30 s)"; fails=$((fails + 1))
  elif ((code != 2)); then
    echo "FAIL: $name: exit $code, want 2: ${err:0:300}"; fails=$((fails + 1))
  elif ! grep -qF -- "$want" <<< "$err"; then
    echo "FAIL: $name: message lacks '$want': ${err:0:300}"; fails=$((fails + 1))
  else
    pass=$((pass + 1))
  fi
done <<< "$cases"
echo "$n cases: $pass passed, $fails failed"
((fails == 0 && n >= 50))
