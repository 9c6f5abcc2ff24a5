#!/usr/bin/env bash
# Regenerate every committed leaderboard result, then the leaderboard page, from scratch:
#   bash leaderboard/regenerate.sh            (from the repository root, ffgym installed)
# Each step resumes where an interrupted run stopped (--resume); delete leaderboard/results to
# start over. WORKERS (default 2) sets the parallel processes; SEEDS (default 5) the job seeds.
set -euo pipefail
cd "$(dirname "$0")/.."
W=${WORKERS:-2}
S=${SEEDS:-5}
R=leaderboard/results
bench() { ffgym bench "$@" --workers "$W" --resume || echo "ffgym bench: failed jobs above (their files record why)"; }

# the paper tasks, each with its paper's controller and objective: generic tuners ...
bench --suite paper --tuners none,standard,random-search,cma-es --seeds "$S" --out $R/paper
# ... the three papers' methods on their own papers' tasks ...
bench --suite paper --tuners xgboost-ilc,xgboost-ilc-loop --tasks linear,circle --seeds "$S" \
  --out $R/paper-xgboost-ilc
bench --suite paper --tuners pre-compensation --tasks circle-h40-0.6,circle-v30-0.6,circle-v40-0.3 \
  --seeds "$S" --out $R/paper-pre-compensation
bench --suite paper --tuners lange-universal,lange-adapted,lange-commands --tasks lange-path1,lange-path2 \
  --budget 60 --seeds "$S" --out $R/paper-lange
# ... and the tuners beyond the papers (norm-optimal / P-type ILC, BO, NGOpt, the moonshot)
bench --suite paper --tuners twin-ilc,no-ilc,p-ilc,bo,ngopt --seeds "$S" --out $R/paper-new
# ... past the elastic floor: ILC on the link error estimated with the gear datasheet
bench --suite paper --tuners flex-ilc --seeds "$S" --out $R/paper-new-flex
# ... and the floor: the oracle reference row (flex-ilc's ILC on the true link error; no tuner,
# never ranked), on the same jobs, at the budgets the tuners ran them with
oracle() { ffgym experiment oracle "$@" --workers "$W" --quiet > /dev/null || echo "oracle: failed jobs above"; }
oracle --seeds "$S" --out $R/paper-oracle
oracle --tasks lange-path1,lange-path2 --budget 60 --seeds "$S" --out $R/paper-oracle-lange
# ... and with a laser tracker granted (what the TCP measurement buys; twin-ilc on 2 seeds)
bench --suite paper-tracker --tuners flex-ilc --seeds "$S" --out $R/paper-tracker --mix  # resumable beside twin-ilc's
bench --suite paper-tracker --tuners twin-ilc --seeds 2 --out $R/paper-tracker --mix
# tune on one path, evaluate on the others; RL and zero-shot tuners were trained beforehand
bench --suite generalization --tuners standard,random-search,cma-es,zero-shot,twin-ilc --seeds "$S" \
  --out $R/generalization
bench --suite generalization --tuners flex-ilc --seeds "$S" --out $R/generalization-flex
bench --suite generalization --tuners sac,ppo,td3 --seeds 3 --out $R/generalization-rl
# held-out paths: the zero-shot and moonshot tuners with 0 runs and with 3 runs on each
python -m ffgym.benchmarks.experiments.tuner_tables heldout --out $R/heldout --seeds 1 --workers "$W" > /dev/null \
  || echo "heldout: failed jobs above"
# one plant perturbation at a time after tuning
bench --suite robustness --tuners standard,random-search,cma-es,xgboost-ilc,pre-compensation \
  --seeds "$S" --out $R/robustness
# train on one robot, evaluate on the others
bench --suite robots --seeds "$S" --out $R/robots
# the CI-sized suite whose numbers leaderboard/check-smoke.json gates on
bench --suite smoke --out $R/smoke

ffgym report $R/paper $R/paper-* $R/generalization $R/generalization-flex $R/generalization-rl \
  $R/robustness $R/robots \
  --out leaderboard --title "ffgym leaderboard" --preamble leaderboard/PREAMBLE.md \
  --write-check leaderboard/check-paper.json --tolerance 5 --html
ffgym reproduce xgboost-ilc --plot leaderboard/plots/papers --quiet > /dev/null
ffgym reproduce lange --plot leaderboard/plots/papers --quiet > /dev/null
ffgym report $R/smoke --out /tmp/ffgym-smoke-report --write-check leaderboard/check-smoke.json --tolerance 5
