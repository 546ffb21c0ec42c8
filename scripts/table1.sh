#!/usr/bin/env bash
# Table 1 and its variants, generated: every row is one `hrc_eval` run on fixed seeds, and the
# tables are written as Markdown into renders/ (the docs quote them; scripts/quote_renders.py
# copies them into README.md and docs/*.md):
#
#   renders/table1.md              Table 1: 50 seeds from 1000000, dynamic mode, argmax actions
#   renders/table1_kinematic.md    the same rows in kinematic mode
#   renders/baselines.md           the README's "scheduling problem" table (20 seeds from 1000,
#                                  random / greedy / proactive-rule, both modes)
#   renders/table1_speed.md        Table 1 under ssm.model=iso15066_speed (the ramp's stop), dynamic
#   renders/table1_commissioned.md Table 1 under configs/commission.yaml (masses + measured stop)
#   renders/ssm_table1.md          the three SSM columns side by side (docs/ssm.md)
#
# Each row's measured line is kept in renders/table1.rows.tsv (with its command, wall time,
# date and machine), so a run of some rows (--rows fast: everything but the planners, e.g. after
# a retrain; the planners do not read the committed runs) re-assembles the tables with the
# stored rows of the others. A row never run shows as "not run" with its command.
#
# Usage: scripts/table1.sh [--tables "table1 kinematic baselines speed commissioned"]
#                          [--rows all|fast|ID[,ID...]] [--list] [--assemble-only]
# Defaults: every table, --rows all (every row but those marked "explicit", which run only when
# named). Wall times on the 2-core machine, measured at nice 19 while a compile shared the cores
# (each row's own time is in its table): a dynamic learned or heuristic row 2-5 min (~95 s on an
# idle machine, docs/experiments.md), 7-11 min under the commissioned SSM; a kinematic row 1-2 s;
# rollout 7 min dynamic, 2.5 min kinematic; tree 14 min (19 min under the speed model); the
# commissioned tree row over 2.5 h (10 seeds took over 30 min; explicit only). --rows fast took
# 106 min, every row but the kinematic tree 2.5 h.
# BIN (default build), THREADS (default 2) and HRC_EVAL_NICE (e.g. "nice -n 19") are honoured.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-build}
THREADS=${THREADS:-2}
CACHE=renders/table1.rows.tsv

tables="table1 kinematic baselines speed commissioned"
rows=all
list=0
assemble_only=0
while [ $# -gt 0 ]; do
  case $1 in
    --tables) tables=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    --list) list=1; shift ;;
    --assemble-only) assemble_only=1; shift ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "error: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

# A table: its cell (the config arguments given to every row), mode(s), episodes, first seed.
# A row: id|class|policy|row settings (space-separated hrc_eval arguments)|label.
# class: fast (learned policies and heuristics), slow (planners), explicit (only when named).
table_cell() {
  case $1 in
    table1|kinematic|baselines) echo "" ;;
    speed) echo "--set ssm.model=iso15066_speed" ;;
    commissioned) echo "--config configs/commission.yaml" ;;
  esac
}
table_modes() {
  case $1 in
    kinematic) echo kinematic ;;
    baselines) echo "kinematic dynamic" ;;
    *) echo dynamic ;;
  esac
}
table_episodes() { case $1 in baselines) echo 20 ;; *) echo 50 ;; esac; }
table_seed() { case $1 in baselines) echo 1000 ;; *) echo 1000000 ;; esac; }
table_rows() {
  case $1 in
    table1|kinematic)
      cat <<'EOF'
proactive|fast|docs/runs/proactive||PPO proactive (default recipe)
ppo_greedy|fast|docs/runs/greedy||PPO greedy (λ = 0)
robust|fast|docs/runs/robust||PPO robust (randomized training)
greedy|fast|greedy||greedy heuristic
rule|fast|proactive-rule||proactive-rule heuristic
rollout|slow|rollout|--set reward.lambda=0.02|*reference: rollout planner (λ 0.02)*
tree|slow|tree|--set reward.lambda=0.02|*reference: tree search (λ 0.02)*
seed|fast|docs/runs/seed|--set perception.mode=seed|PPO seed (the thesis's observation: no task, no time left)
tracked|fast|docs/runs/tracked|--set perception.mode=tracked|PPO tracked (default recipe, tracked perception, default operator only)
deployable|fast|docs/runs/deployable|--set perception.mode=tracked|**PPO deployable** (tracked perception, randomized operators and SSM)
EOF
      ;;
    baselines)
      cat <<'EOF'
random|fast|random||random
greedy|fast|greedy||greedy
rule|fast|proactive-rule||proactive-rule
EOF
      ;;
    speed)
      cat <<'EOF'
greedy|fast|greedy||greedy heuristic
rule|fast|proactive-rule||proactive-rule heuristic
tree|slow|tree|--set reward.lambda=0.02|tree search (λ 0.02; reads the human's internals)
proactive|fast|docs/runs/proactive||PPO proactive (trained under today's SSM; oracle)
deployable|fast|docs/runs/deployable|--set perception.mode=tracked|PPO deployable (tracked; trained under today's SSM)
EOF
      ;;
    commissioned)
      cat <<'EOF'
greedy|fast|greedy||greedy heuristic
rule|fast|proactive-rule||proactive-rule heuristic
tree|explicit|tree|--set reward.lambda=0.02|tree search (λ 0.02; reads the human's internals)
proactive|fast|docs/runs/proactive||PPO proactive (trained under today's SSM; oracle)
deployable|fast|docs/runs/deployable|--set perception.mode=tracked|PPO deployable (tracked; trained under today's SSM)
commissioned|fast|docs/runs/commissioned||**PPO commissioned** (`docs/runs/commissioned`: trained under the commissioned SSM; oracle)
EOF
      ;;
    *) echo "error: unknown table '$1' (tables: table1 kinematic baselines speed commissioned)" >&2
       exit 2 ;;
  esac
}

for t in $tables; do
  case $t in
    table1|kinematic|baselines|speed|commissioned) ;;
    *) echo "error: unknown table '$t' (tables: table1 kinematic baselines speed commissioned)" >&2
       exit 2 ;;
  esac
done
case $rows in
  all|fast) ;;
  *) for id in ${rows//,/ }; do
       found=0
       for t in $tables; do
         table_rows "$t" | cut -d'|' -f1 | grep -qx "$id" && found=1
       done
       if [ "$found" = 0 ]; then
         echo "error: --rows: no row '$id' in the tables $tables (scripts/table1.sh --list)" >&2
         exit 2
       fi
     done ;;
esac

selected() {  # selected ID CLASS
  case $rows in
    all) [ "$2" != explicit ] ;;
    fast) [ "$2" = fast ] ;;
    *) case ",$rows," in *",$1,"*) return 0 ;; *) return 1 ;; esac ;;
  esac
}

machine() {
  local cpu os
  cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
  os=$(. /etc/os-release 2>/dev/null && echo "$PRETTY_NAME")
  echo "$(nproc)-core ${cpu:-unknown CPU}, ${os:-unknown OS}"
}

# the command of a row, as a string (the docs show it)
row_command() {  # TABLE MODE POLICY SETTINGS
  local cell
  cell=$(table_cell "$1")
  echo "$BIN/hrc_eval${cell:+ $cell} --policy $3${4:+ $4} --episodes $(table_episodes "$1") --seed $(table_seed "$1") --threads $THREADS --set env.physics=$2"
}

run_row() {  # TABLE MODE ID POLICY SETTINGS
  local cmd out err t0 t1 wall line key tmp
  cmd=$(row_command "$1" "$2" "$4" "$5")
  out=$(mktemp) err=$(mktemp)
  echo "table1.sh: $1 $2 $3: $cmd" >&2
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  if ! ${HRC_EVAL_NICE:-} $cmd < /dev/null > "$out" 2> "$err"; then
    cat "$err" >&2
    rm -f "$out" "$err"
    echo "error: row $1/$2/$3 failed: $cmd" >&2
    exit 3
  fi
  t1=$(date +%s.%N)
  wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.0f", b - a }')
  line=$(sed -n 3p "$out")
  rm -f "$out" "$err"
  case $line in
    "| $4 | $2 | "*) ;;
    *) echo "error: unexpected hrc_eval output for $1/$2/$3: '$line'" >&2; exit 3 ;;
  esac
  key="$1/$2/$3"
  tmp=$(mktemp)
  { [ -f "$CACHE" ] && awk -F'\t' -v k="$key" '$1 != k' "$CACHE"
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$key" "$(date -u +%F)" "$(machine)" "$wall" "$cmd" "$line"
  } | sort > "$tmp"
  chmod 644 "$tmp"
  mv "$tmp" "$CACHE"
  echo "table1.sh: $key: ${wall} s" >&2
}

if [ "$list" = 1 ]; then
  for t in $tables; do
    for m in $(table_modes "$t"); do
      table_rows "$t" | while IFS='|' read -r id class policy settings label; do
        printf '%-13s %-9s %-12s %-8s %s\n' "$t" "$m" "$id" "$class" "$(row_command "$t" "$m" "$policy" "$settings")"
      done
    done
  done
  exit 0
fi

if [ "$assemble_only" = 0 ]; then
  for t in $tables; do
    for m in $(table_modes "$t"); do
      while IFS='|' read -r id class policy settings label; do
        if selected "$id" "$class"; then
          run_row "$t" "$m" "$id" "$policy" "$settings"
        fi
      done < <(table_rows "$t")
    done
  done
fi

# ---- assembly: every table from the stored rows -----------------------------------------------
specs=$(mktemp)
for t in table1 kinematic baselines speed commissioned; do
  for m in $(table_modes "$t"); do
    table_rows "$t" | while IFS='|' read -r id class policy settings label; do
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "$m" "$id" "$class" "$label" \
        "$(row_command "$t" "$m" "$policy" "$settings")" "$policy${settings:+ $settings}" \
        "$(table_cell "$t")" "$(table_episodes "$t")" "$(table_seed "$t")"
    done
  done
done > "$specs"
[ -f "$CACHE" ] || : > "$CACHE"
/usr/bin/python3 - "$specs" "$CACHE" "$BIN" "$THREADS" <<'PY'
import os, sys
from collections import OrderedDict

specs_file, cache_file, bin_dir, threads = sys.argv[1:5]
specs = [l.rstrip("\n").split("\t") for l in open(specs_file, encoding="utf-8") if l.strip()]
cache = {}
for l in open(cache_file, encoding="utf-8"):
    if l.strip():
        key, date, machine, wall, cmd, row = l.rstrip("\n").split("\t")
        cache[key] = dict(date=date, machine=machine, wall=int(wall), cmd=cmd, row=row)

HEADER = ("| policy | physics | episodes | cycle time (min) | halts / episode | halted (s) | "
          "slowed (s) | min separation (m) | waits | tool changes | opposite side | success |")
NCOL = HEADER.count("|") - 1
def expected(id_, cls, mode):
    if cls == "explicit":
        return "expected over 2.5 h"
    if id_ == "tree":
        return "expected 11-20 min"
    if id_ == "rollout":
        return "expected 2.5-7 min"
    return "expected 2-11 min" if mode == "dynamic" else "expected a few s"
OUT = {("table1", "dynamic"): "renders/table1.md",
       ("kinematic", "kinematic"): "renders/table1_kinematic.md",
       ("baselines", None): "renders/baselines.md",
       ("speed", "dynamic"): "renders/table1_speed.md",
       ("commissioned", "dynamic"): "renders/table1_commissioned.md"}
TITLE = {"table1": "Table 1: 50 seeds from 1000000 (never used in training), dynamic mode",
         "kinematic": "Table 1 in kinematic mode: 50 seeds from 1000000",
         "baselines": "The baselines: 20 seeds from 1000, default config, both fidelity modes",
         "speed": "Table 1 under `ssm.model=iso15066_speed` (the ramp's stop): 50 seeds from "
                  "1000000, dynamic mode",
         "commissioned": "Table 1 under `configs/commission.yaml` (payload masses and the "
                         "measured stopping table): 50 seeds from 1000000, dynamic mode"}

def cells(row):
    return [c.strip() for c in row.strip().strip("|").split("|")]

def relabel(row, label):
    c = cells(row)
    c[0] = label
    return "| " + " | ".join(c) + " |"

def write(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)

def machines(entries):
    ms = OrderedDict()
    for e in entries:
        ms[e["machine"]] = 1
    return "; ".join(ms) if ms else "(no row run yet)"

tables = OrderedDict()
cellargs, episodes, seeds = {}, {}, {}
for t, m, id_, cls, label, cmd, settings, cell, ep, seed in specs:
    tables.setdefault(t, []).append((m, id_, cls, label, cmd, settings))
    cellargs[t], episodes[t], seeds[t] = cell, ep, seed

for t, rows in tables.items():
    modes = list(OrderedDict((r[0], 1) for r in rows))
    path = OUT[(t, None)] if (t, None) in OUT else OUT[(t, modes[0])]
    entries = [cache.get("%s/%s/%s" % (t, m, id_)) for m, id_, *_ in rows]
    have = [e for e in entries if e]
    cell = cellargs[t]
    lines = [TITLE[t] + ", argmax actions, mean ± 95%% CI (Student t). Generated by "
             "`scripts/table1.sh` into `%s` on a %s; each row is `%s/hrc_eval%s --policy POLICY "
             "[settings] --episodes %s --seed %s --threads %s --set env.physics=MODE` (list "
             "below)." % (path, machines(have), bin_dir, " " + cell if cell else "",
                          episodes[t], seeds[t], threads),
             "", HEADER, "|" + "---|" * NCOL]
    for (m, id_, cls, label, cmd, settings), e in zip(rows, entries):
        if e:
            lines.append(relabel(e["row"], label))
        else:
            c = [label, m, "", "not run yet (`scripts/table1.sh --tables %s --rows %s`, %s)"
                 % (t, id_, expected(id_, cls, m))] + [""] * (NCOL - 4)
            lines.append("| " + " | ".join(c) + " |")
    lines += ["", "Rows (policy and settings; wall time of the row; date):", ""]
    for (m, id_, cls, label, cmd, settings), e in zip(rows, entries):
        name = label if len(modes) == 1 else "%s, %s" % (label, m)
        if e:
            lines.append("- %s: `%s`; %d s; %s" % (name, e["cmd"], e["wall"], e["date"]))
        else:
            lines.append("- %s: `%s`; not run yet" % (name, cmd))
    write(path, "\n".join(lines) + "\n")
    print("table1.sh: wrote %s (%d of %d rows measured)" % (path, len(have), len(rows)))

# The SSM comparison of docs/ssm.md: cycle time / halts per SSM, from the three dynamic tables.
def short(e):
    if not e:
        return ""
    c = cells(e["row"])
    s = "%s / %s" % (c[3], c[4])
    return s if c[-1] == "100%" else "%s, %s" % (s, c[-1])

order = [("greedy", "greedy heuristic"), ("rule", "proactive-rule heuristic"),
         ("tree", "tree search (λ 0.02; reads the human's internals)"),
         ("proactive", "PPO proactive (trained under today's SSM; oracle)"),
         ("deployable", "PPO deployable (tracked; trained under today's SSM)"),
         ("commissioned", "**PPO commissioned** (`docs/runs/commissioned`: trained under the "
                          "commissioned SSM; oracle)")]
cols = [("table1", "today: constant S_p"), ("speed", "speed model, the ramp's stop"),
        ("commissioned", "commissioned: masses + measured table")]
lines = ["Table 1 under the three SSM settings: 50 seeds from 1000000, dynamic mode, argmax "
         "actions; cycle time (min) / halts per episode, mean ± 95% CI, and the share of orders "
         "finished where it is not 100%. Generated by `scripts/table1.sh` into "
         "`renders/ssm_table1.md` from `renders/table1.md`, `renders/table1_speed.md` and "
         "`renders/table1_commissioned.md` (their rows' commands and machines are listed there).",
         "", "| policy (Table 1, dynamic, 50 seeds) | " + " | ".join(h for _, h in cols) + " |",
         "|" + "---|" * (len(cols) + 1)]
for id_, label in order:
    row = []
    for t, _ in cols:
        spec = [r for r in tables[t] if r[1] == id_]
        if not spec:
            row.append("")
            continue
        e = cache.get("%s/dynamic/%s" % (t, id_))
        row.append(short(e) if e else "not run yet (`scripts/table1.sh --tables %s --rows %s`, %s)"
                   % (t, id_, expected(id_, spec[0][2], "dynamic")))
    lines.append("| %s | %s |" % (label, " | ".join(row)))
write("renders/ssm_table1.md", "\n".join(lines) + "\n")
print("table1.sh: wrote renders/ssm_table1.md")
PY
rm -f "$specs"
