#!/bin/bash
# The accuracy protocol: RECIPEs trained and scored on 4 folds of ../shared/data/robocup_ml, split
# by recording session, so that a gain can be told from noise (fold means and ranges).
#   bash bench/accuracy.sh [--budget 5m] [--threads 1] [--jobs 2] [--folds 1,2,3,4]
#                          [--out DIR] [--seed S] RECIPE...
#   bash bench/accuracy.sh --make-fold K [--out DIR]   only makes fold K's B + V dataset (train:
#                          B + V, test: T, convert's defaults) and prints its folder
#                          (bench/sweep_fold.sh sweeps on it)
# RECIPE: a file of bench/recipes/ (or a path), lines of
#   cfg: examples/xyolo.cfg             a cfg (default: none, xyolo train's own choice)
#   cfg: init-cfg --size 320x416        or one made by `xyolo init-cfg` from the fold's dataset
#   edit: learning_rate=0.01 burn_in=200   key=value lines of the cfg replaced (every section)
#   edit: yolo.iou_loss=ciou               SECTION.KEY=VALUE: set in every [SECTION] (added where
#                                          the key is missing)
#   train: --augment examples/augment-light.yaml   more `xyolo train` flags
#   base: RECIPE 15m   first train the fold's base: RECIPE on B + 2,000 synthetic scenes (seed
#                      1001, as scripts/make-base-models.sh) for 15m; then `cfg: base` is the base's
#                      cfg, and BASE in `train:` its model folder (e.g. `--init-from BASE`)
#   budget: 5m         this recipe's budget (default: --budget)
#   seed: 2            this recipe's training seed (default: --seed; a base keeps its own recipe's),
#                      so that a second run of a row lives beside the first
#   convert: --foot-side-scale 2   `xyolo convert` flags of the recipe's data (and test labels)
#   synth: --size 320x416   `xyolo synth` flags of the base's 2,000 flat synthetic scenes (default:
#                      synth's own, 416x320 landscape; robocup_ml's frames are 608x800 portrait)
#   train-on: v100     what the run trains on: bv (B + V, default), v100 (100 images of V), r10
#                      (10% of B + V), bvp (B + V and 1,000 of its frames, or place's -n, with
#                      more balls placed on their ground, `xyolo synth --place-balls`), or none
#                      (the base itself is scored: no fine-tuning)
#   place: --ball examples/meshes/ball-yellow.gltf   more `xyolo synth --place-balls` flags of
#                      bvp's placed frames (drawn from B + V only, seed 1001)
#   base-on: m         what the base trains on: bs (B + synthetic, default), bsb (the same with B
#                      listed as often as matches the synthetic count), b (B only), s (2,000
#                      flat synthetic scenes only) or m (2,000 mesh scenes of
#                      examples/scenes/robocup-ml.yaml only); s and m bases hold no real image, so
#                      one base serves every fold
# Each fold puts whole sessions in three parts: test T, venue V (>= 100 images) and base B. Screening
# runs train on B + V and are scored on T with `xyolo eval` (mAP@0.5, per-class AP, F1 at the
# model's threshold). Every run is rerun by the command its folder's command.txt holds. Finished
# runs (eval.json present) are not run again: a stopped sweep continues where it was.
# Writes DIR/results.csv (a row per run) and DIR/summary.md (per recipe: mean and range over folds).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
x=${XYOLO:-$root/build/apps/xyolo}
budget=5m threads=1 jobs=2 folds=1,2,3,4 out=$root/out/accuracy seed=1 make_fold_only=
while [ $# -gt 0 ]; do
  case $1 in
    --budget) budget=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --folds) folds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --make-fold) make_fold_only=$2; shift 2 ;;
    -*) echo "accuracy.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
[ $# -gt 0 ] || [ -n "$make_fold_only" ] || { sed -n '2,/^set /{/^set /!p}' "$0" >&2; exit 2; }  # the header above
shared=$root/../shared/data
# The shipped bases saw every session, the test sessions too: a fold's run never starts from them
# (a recipe's `base:` trains the fold's own base instead).
export XYOLO_MODELS=$out/no-shipped-models
[ -f "$shared/robocup_ml.imagetagger.txt" ] || { echo "accuracy.sh: ../shared/data/robocup_ml is absent" >&2; exit 77; }
grep -m1 'model name' /proc/cpuinfo
mkdir -p "$out"

# The folds: test sessions | venue sessions (the rest is the base). Every session but 20190606_r4
# is a test session once; each venue part holds at least 100 images.
fold_parts() {
  case $1 in
    1) echo "20190606_r2 20220716_r4|20220715_r7" ;;
    2) echo "20230709_r6 20230709_r8|20190606_r4 20220716_r2" ;;
    3) echo "20220715_r7 20220716_r2|20190606_r4 20190606_r2" ;;
    4) echo "20220716_r6 20230709_r5|20220716_r4 20190606_r2" ;;
    *) echo "accuracy.sh: no fold $1 (1-4)" >&2; exit 2 ;;
  esac
}

# One conversion of the whole export (convert's defaults, or a recipe's `convert:` flags) per data
# folder; each fold is a folder of lists over its images (symlinked), so that every fold sees the
# same labels.
ensure_data() {
  local dir=$1 flags=$2
  [ -f "$dir/all/obj.data" ] && return
  rm -rf "$dir/all.tmp" && mkdir -p "$dir"
  "$x" convert "$shared/robocup_ml.imagetagger.txt" --images "$shared/robocup_ml/images" \
    -o "$dir/all.tmp" --quiet $flags > /dev/null
  mv "$dir/all.tmp" "$dir/all"
}
# ensure_scenes RECIPE_FILE DIR FLAGS: the synthetic scenes the recipe's parts (train-on, base-on)
# use, drawn (the shipped bases' seed, never the demo's) and converted with FLAGS; none for the
# others (2,000 scenes take minutes).
ensure_scenes() {
  local recipe=$1 dir=$2 flags=$3 part parts
  parts=$(recipe_value "$recipe" train-on)
  if [ -n "$(recipe_value "$recipe" base)" ]; then
    part=$(recipe_value "$recipe" base-on); parts="$parts ${part:-bs}"
  fi
  for part in $parts; do
    case $part in
      m) ensure_mesh "$dir" "$flags" ;;
      s | bs | bsb) ensure_synth "$dir" "$flags" "$(recipe_value "$recipe" synth)" ;;
    esac
  done
}
# ensure_mesh DIR FLAGS: DIR/synth-mesh-ds, 2,000 mesh scenes of examples/scenes/robocup-ml.yaml.
ensure_mesh() {
  local dir=$1 flags=$2
  [ -f "$dir/synth-mesh-ds/obj.data" ] && return
  [ -f "$out/synth-mesh/annotations.yaml" ] ||
    "$x" synth --scene "$root/examples/scenes/robocup-ml.yaml" -n 2000 --seed 1001 -o "$out/synth-mesh" --quiet
  rm -rf "$dir/synth-mesh-ds.tmp"
  "$x" convert "$out/synth-mesh/annotations.yaml" --images "$out/synth-mesh/images" --test-fraction 0 \
    -o "$dir/synth-mesh-ds.tmp" --quiet $flags > /dev/null
  mv "$dir/synth-mesh-ds.tmp" "$dir/synth-mesh-ds"
}
# ensure_synth DIR CONVERT_FLAGS SYNTH_FLAGS: DIR/synth-ds$(synth_tag SYNTH_FLAGS), the fold bases'
# flat synthetic scenes drawn with SYNTH_FLAGS.
synth_tag() { if [ -n "$1" ]; then echo "-synth-$(echo "$1" | md5sum | cut -c1-8)"; fi; }
ensure_synth() {
  local dir=$1 flags=$2 synth_flags=$3 tag
  tag=$(synth_tag "$synth_flags")
  [ -f "$dir/synth-ds$tag/obj.data" ] && return
  [ -f "$out/synth$tag/annotations.yaml" ] ||
    "$x" synth -n 2000 --seed 1001 $synth_flags -o "$out/synth$tag" --quiet
  rm -rf "$dir/synth-ds$tag.tmp"
  "$x" convert "$out/synth$tag/annotations.yaml" --images "$out/synth$tag/images" --test-fraction 0 \
    -o "$dir/synth-ds$tag.tmp" --quiet $flags > /dev/null
  mv "$dir/synth-ds$tag.tmp" "$dir/synth-ds$tag"
}
# ensure_placed K CONVERT_FLAGS PLACE_FLAGS: $data/placed-fold$K$(synth_tag PLACE_FLAGS), 1,000
# frames (or PLACE_FLAGS' -n) of fold K's B + V (never T) with balls placed on their ground,
# converted.
ensure_placed() {
  local k=$1 flags=$2 place_flags=$3 tag parts t_pattern frames count="-n 1000"
  [[ " $place_flags " == *" -n "* ]] && count=""
  tag=$(synth_tag "$place_flags")
  [ -f "$data/placed-fold$k$tag/obj.data" ] && return
  parts=$(fold_parts "$k"); t_pattern=$(echo "${parts%|*}" | sed 's/ /|/g')
  frames=$out/placed-fold$k$tag
  if [ ! -f "$frames/annotations.yaml" ]; then
    grep -v -E "^($t_pattern)_" "$shared/robocup_ml.imagetagger.txt" > "$out/placed-fold$k$tag.txt"
    rm -rf "$frames"
    "$x" synth --place-balls "$out/placed-fold$k$tag.txt" --images "$shared/robocup_ml/images" \
      --ball-diameter 0.22 $count --seed 1001 $place_flags -o "$frames" --quiet > /dev/null
  fi
  rm -rf "$data/placed-fold$k$tag.tmp"
  "$x" convert "$frames/annotations.yaml" --images "$frames/images" --test-fraction 0 \
    -o "$data/placed-fold$k$tag.tmp" --quiet $flags > /dev/null
  mv "$data/placed-fold$k$tag.tmp" "$data/placed-fold$k$tag"
}
data_folder() {  # data_folder FLAGS: where a conversion with FLAGS lives
  if [ -z "$1" ]; then echo "$out/data"; else echo "$out/data-$(echo "$1" | md5sum | cut -c1-8)"; fi
}
make_fold() {  # make_fold K PART DIR: PART = bv (B + V), b (B), v100 (100 images of V), r10 (10% of B + V), bvp (B + V + placed frames), bs (B + synthetic), bsb (B repeated + synthetic), s / m (flat / mesh synthetic only); test T
  # The flat synthetic scenes are those of $synth_tag, the placed frames those of $place_tag
  # (run_one sets them).
  local k=$1 part=$2 dir=$3 parts test venue
  parts=$(fold_parts "$k"); test=${parts%|*}; venue=${parts#*|}
  [ -f "$dir/obj.data" ] && return
  mkdir -p "$dir.tmp"
  ln -sfn "$data/all/images" "$dir.tmp/images"
  ln -sfn "$data/all/labels" "$dir.tmp/labels"
  # A dataset names only files inside its folder: the synthetic sets are linked in.
  ln -sfn "$data/synth-ds${synth_tag:-}" "$dir.tmp/synth"
  ln -sfn "$data/synth-mesh-ds" "$dir.tmp/synth-mesh"
  [ "$part" = bvp ] && ln -sfn "$data/placed-fold$k${place_tag:-}" "$dir.tmp/placed"
  cp "$data/all/obj.names" "$dir.tmp/"
  printf 'classes = 2\ntrain = train.txt\nvalid = test.txt\nnames = obj.names\nbackup = backup/\n' > "$dir.tmp/obj.data"
  cat "$data/all/train.txt" "$data/all/test.txt" | sort > "$dir.tmp/all.txt"
  local t_pattern v_pattern
  t_pattern=$(echo "$test" | sed 's/ /|/g'); v_pattern=$(echo "$venue" | sed 's/ /|/g')
  grep -E "images/($t_pattern)_" "$dir.tmp/all.txt" > "$dir.tmp/test.txt"
  grep -v -E "images/($t_pattern|$v_pattern)_" "$dir.tmp/all.txt" > "$dir.tmp/b.txt"
  local synth_list=$data/synth-ds${synth_tag:-}/train.txt
  case $part in
    b) cp "$dir.tmp/b.txt" "$dir.tmp/train.txt" ;;
    bs) cat "$dir.tmp/b.txt" > "$dir.tmp/train.txt"
        sed "s|^|synth/|" "$synth_list" >> "$dir.tmp/train.txt" ;;
    bsb) # B listed as many times as it takes to match the synthetic scenes' count
         local b_count copies
         b_count=$(wc -l < "$dir.tmp/b.txt")
         copies=$(( ($(wc -l < "$synth_list") + b_count / 2) / b_count ))
         for _ in $(seq "$copies"); do cat "$dir.tmp/b.txt"; done > "$dir.tmp/train.txt"
         sed "s|^|synth/|" "$synth_list" >> "$dir.tmp/train.txt" ;;
    v100) grep -E "images/($v_pattern)_" "$dir.tmp/all.txt" |  # 100 of V, in a fixed shuffle
          shuf -n 100 --random-source=<(yes) > "$dir.tmp/train.txt" ;;
    r10) grep -v -E "images/($t_pattern)_" "$dir.tmp/all.txt" > "$dir.tmp/bv.txt"  # 10% of B + V, fixed shuffle
         shuf -n $(( ($(wc -l < "$dir.tmp/bv.txt") + 9) / 10 )) --random-source=<(yes) "$dir.tmp/bv.txt" > "$dir.tmp/train.txt"
         rm "$dir.tmp/bv.txt" ;;
    s) sed "s|^|synth/|" "$synth_list" > "$dir.tmp/train.txt" ;;
    m) sed "s|^|synth-mesh/|" "$data/synth-mesh-ds/train.txt" > "$dir.tmp/train.txt" ;;
    bvp) grep -v -E "images/($t_pattern)_" "$dir.tmp/all.txt" > "$dir.tmp/train.txt"
         sed "s|^|placed/|" "$data/placed-fold$k${place_tag:-}/train.txt" >> "$dir.tmp/train.txt" ;;
    *) grep -v -E "images/($t_pattern)_" "$dir.tmp/all.txt" > "$dir.tmp/train.txt" ;;
  esac
  rm "$dir.tmp/all.txt" "$dir.tmp/b.txt"
  mv "$dir.tmp" "$dir"
}

if [ -n "$make_fold_only" ]; then
  data=$(data_folder "")
  ensure_data "$data" "" > /dev/null
  make_fold "$make_fold_only" bv "$data/fold$make_fold_only-bv"
  echo "$data/fold$make_fold_only-bv"
  exit 0
fi

# recipe_value FILE KEY: the value of "KEY:" (empty when absent).
recipe_value() { sed -n "s/^$2:[[:space:]]*//p" "$1" | head -1; }

recipe_file() {  # recipe_file NAME: the recipe's path
  local recipe=$1
  [ -f "$recipe" ] || recipe=$root/bench/recipes/$recipe.recipe
  [ -f "$recipe" ] || { echo "accuracy.sh: no recipe $recipe" >&2; exit 2; }
  echo "$recipe"
}

# train_run RECIPE_FILE FOLD DIR DATASET BUDGET [BASE_MODEL]: DIR/run trained by the recipe.
train_run() {
  local recipe=$1 k=$2 dir=$3 ds=$4 run_budget=$5 base_model=${6:-} cfg edit flags
  mkdir -p "$dir"
  cfg=$(recipe_value "$recipe" cfg); edit=$(recipe_value "$recipe" edit); flags=$(recipe_value "$recipe" train)
  flags=${flags//BASE/$base_model}
  local cfg_flag=""
  if [ "$cfg" = base ]; then
    cp "$base_model/model.cfg" "$dir/recipe.cfg"
    cfg_flag="--cfg $dir/recipe.cfg"
  elif [[ $cfg == init-cfg* ]]; then
    "$x" init-cfg "$ds" ${cfg#init-cfg} -o "$dir/recipe.cfg" > /dev/null
    cfg_flag="--cfg $dir/recipe.cfg"
  elif [ -n "$cfg" ]; then
    cp "$root/$cfg" "$dir/recipe.cfg" 2> /dev/null || cp "$cfg" "$dir/recipe.cfg"
    cfg_flag="--cfg $dir/recipe.cfg"
  fi
  if [ -n "$edit" ]; then
    [ -n "$cfg_flag" ] || { "$x" init-cfg "$ds" -o "$dir/recipe.cfg" > /dev/null; cfg_flag="--cfg $dir/recipe.cfg"; }
    for kv in $edit; do
      local key=${kv%%=*} value=${kv#*=}
      if [[ $key == *.* ]]; then  # SECTION.KEY: replaced within each [SECTION], or added to it
        awk -v section="[${key%%.*}]" -v key="${key#*.}" -v value="$value" '
          function flush() { if (inside && !done) print key "=" value; inside = 0 }
          /^\[/ { flush(); inside = ($0 == section); done = 0 }
          inside && $0 ~ "^" key "[[:space:]]*=" { print key "=" value; done = 1; next }
          { print } END { flush() }' "$dir/recipe.cfg" > "$dir/recipe.cfg.tmp"
        mv "$dir/recipe.cfg.tmp" "$dir/recipe.cfg"
      else
        sed -i "s/^${key}[[:space:]]*=.*/$kv/" "$dir/recipe.cfg"
      fi
    done
  fi
  local run_seed
  run_seed=$(recipe_value "$recipe" seed); run_seed=${run_seed:-$seed}
  local command="$x train $ds -o $dir/run $cfg_flag --budget $run_budget --threads $threads --seed $run_seed --quiet $flags"
  echo "$command" > "$dir/command.txt"
  rm -rf "$dir/run"
  (cd "$root" && eval "$command") > "$dir/train.log" 2>&1
}

run_one() {  # run_one RECIPE_FILE FOLD
  local recipe=$1 k=$2 name dir ds base base_model="" part data conversion synth_tag place_tag
  name=$(basename "$recipe" .recipe)
  dir=$out/runs/$name/fold$k
  [ -f "$dir/eval.json" ] && return
  conversion=$(recipe_value "$recipe" convert)
  data=$(data_folder "$conversion")  # make_fold reads it
  ensure_data "$data" "$conversion"
  ensure_scenes "$recipe" "$data" "$conversion"
  synth_tag=$(synth_tag "$(recipe_value "$recipe" synth)")  # make_fold reads it
  place_tag=$(synth_tag "$(recipe_value "$recipe" place)")  # and this
  base=$(recipe_value "$recipe" base)
  if [ -n "$base" ]; then  # the fold's base, trained once per base recipe and budget
    local base_recipe base_dir base_on
    base_recipe=$(recipe_file "${base% *}")
    base_on=$(recipe_value "$recipe" base-on); base_on=${base_on:-bs}
    base_dir=$out/bases/$(basename "$base_recipe" .recipe)-${base#* }$(basename "$data" | sed 's/^data//')
    local base_data=$base_on$synth_tag suffix=-$base_on  # the base's dataset: fold$k-$base_data
    [ "$base_on" = bs ] && suffix=  # the default's folders keep their first names
    base_dir=$base_dir$synth_tag$suffix
    case $base_on in  # bases of real images are the fold's own; synthetic-only bases serve every fold
      b | bs | bsb) base_dir=$base_dir/fold$k ;;
      *) base_dir=$base_dir/all-folds ;;
    esac
    base_model=$base_dir/run/model
    # Bases that serve every fold are trained by one job: the others wait for its `done`.
    if [[ $base_dir == */all-folds ]] && ! mkdir "$base_dir.lock" 2> /dev/null; then
      while [ ! -f "$base_dir/done" ] && [ -d "$base_dir.lock" ]; do sleep 10; done
    fi
    if [ ! -f "$base_dir/done" ]; then
      make_fold "$k" "$base_on" "$data/fold$k-$base_data"
      train_run "$base_recipe" "$k" "$base_dir" "$data/fold$k-$base_data" "${base#* }" ||
        { rmdir "$base_dir.lock" 2> /dev/null; echo "$name fold $k: the base failed (see $base_dir/train.log)" >&2; return; }
      touch "$base_dir/done"
    fi
    rmdir "$base_dir.lock" 2> /dev/null || true
  fi
  part=$(recipe_value "$recipe" train-on); part=${part:-bv}
  if [ "$part" = none ]; then  # the base scored as it is, on the fold's test sessions
    ds=$data/fold$k-bv
    make_fold "$k" bv "$ds"
    mkdir -p "$dir/run" && ln -sfn "$base_model" "$dir/run/model"
    echo "(the base, not fine-tuned) $base_model" > "$dir/command.txt"
  else
    ds=$data/fold$k-$part
    [ "$part" = bvp ] && ds=$ds${place_tag:-}  # recipes with other placed frames get their own
    make_fold "$k" "$part" "$ds"
    local run_budget
    run_budget=$(recipe_value "$recipe" budget)
    train_run "$recipe" "$k" "$dir" "$ds" "${run_budget:-$budget}" "$base_model" ||
      { echo "$name fold $k: train failed (see $dir/train.log)" >&2; return; }
  fi
  "$x" eval "$dir/run/model" "$ds" --json --threads "$threads" --quiet > "$dir/eval.json.tmp" 2> "$dir/eval.log" &&
    mv "$dir/eval.json.tmp" "$dir/eval.json"
  echo "$name fold $k: $(python3 -c 'import json,sys; print("test mAP@0.5 %.1f%%" % (100 * json.load(open(sys.argv[1]))["map50"]))' "$dir/eval.json")"
}

# The queue: every recipe on every fold, `jobs` at a time. The data is made first, once per
# conversion, so that parallel jobs do not make it twice.
queue=()
for recipe in "$@"; do
  recipe=$(recipe_file "$recipe")
  conversion=$(recipe_value "$recipe" convert)
  ensure_data "$(data_folder "$conversion")" "$conversion"
  ensure_scenes "$recipe" "$(data_folder "$conversion")" "$conversion"
  for k in ${folds//,/ }; do
    if [ "$(recipe_value "$recipe" train-on)" = bvp ]; then
      data=$(data_folder "$conversion") ensure_placed "$k" "$conversion" "$(recipe_value "$recipe" place)"
    fi
    queue+=("$recipe $k")
  done
done
for item in "${queue[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do sleep 5; done
  run_one $item &
  sleep 2
done
wait

python3 - "$out" <<'PY'
import csv, glob, json, os, sys
out = sys.argv[1]
rows = []
for path in sorted(glob.glob(os.path.join(out, "runs", "*", "fold*", "eval.json"))):
    e = json.load(open(path))
    run_dir = os.path.join(os.path.dirname(path), "run")
    loss_csv = os.path.join(run_dir, "loss.csv")
    last = list(csv.DictReader(open(loss_csv)))[-1:] if os.path.exists(loss_csv) else []
    per_class = {c["name"]: c["ap50"] for c in e.get("per_class", [])}
    rows.append({
        "recipe": path.split(os.sep)[-3], "fold": path.split(os.sep)[-2][4:],
        "map50": e["map50"], "ball_ap": per_class.get("ball", ""), "goalpost_ap": per_class.get("goalpost", ""),
        "f1": e.get("f1", ""), "iterations": last[0]["iteration"] if last else "",
        "command": open(os.path.join(os.path.dirname(path), "command.txt")).read().strip()})
with open(os.path.join(out, "results.csv.tmp"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["recipe"])
    w.writeheader(); w.writerows(rows)
os.replace(os.path.join(out, "results.csv.tmp"), os.path.join(out, "results.csv"))
def pct(v): return f"{100 * v:.1f}"
lines = ["| recipe | folds | test mAP@0.5 mean [min, max] | ball AP | post-foot AP | F1 | iterations |", "|---|---|---|---|---|---|---|"]
for recipe in sorted({r["recipe"] for r in rows}):
    rs = [r for r in rows if r["recipe"] == recipe]
    m = [r["map50"] for r in rs]
    mean = lambda key: sum(float(r[key] or 0) for r in rs) / len(rs)
    lines.append(f"| {recipe} | {len(rs)} | **{pct(sum(m) / len(m))}** [{pct(min(m))}, {pct(max(m))}] | "
                 f"{pct(mean('ball_ap'))} | {pct(mean('goalpost_ap'))} | {mean('f1'):.2f} | "
                 f"{int(mean('iterations')) if all(r['iterations'] != '' for r in rs) else ''} |")
open(os.path.join(out, "summary.md.tmp"), "w").write("\n".join(lines) + "\n")
os.replace(os.path.join(out, "summary.md.tmp"), os.path.join(out, "summary.md"))
print("\n".join(lines))
PY
