#!/bin/bash
# A/B of room pairs an hour at 960x540: NEW (main HEAD, /tmp/ci), BASE (1b97dcf, /tmp/bench), OLD (783e5d6, before the
# shaped glass, /tmp/new), NEWPTS (main with point lamps, as OLD had); two rounds in counterbalanced order.
set -u
(cd /tmp/ci && git fetch -q /work/main main && git checkout -q FETCH_HEAD && git log --oneline -1) > /tmp/ab/commits.txt
(cd /tmp/bench && git log --oneline -1; cd /tmp/new && git log --oneline -1) >> /tmp/ab/commits.txt
CFG="default:spp=8,denoise=true,rr_depth=2"
ROOMS=${ROOMS:-2}
run() { # name dir [sets...]
  local name=$1 dir=$2; shift 2
  (cd $dir && rm -rf ~/.drjit 2>/dev/null; .venv/bin/python bench/render_bench.py --preset room --sizes 960x540 --scenes $ROOMS --config $CFG "$@" > /tmp/ab/${name}_$R.json 2> /tmp/ab/${name}_$R.err)
  echo "$(date +%T) $name round $R done"
}
PTS="--set lights.lamp_radius=null --set lights.key_radius=null"
R=1; run new /tmp/ci; run base /tmp/bench; run old /tmp/new; run newpts /tmp/ci $PTS
R=2; run newpts /tmp/ci $PTS; run old /tmp/new; run base /tmp/bench; run new /tmp/ci
echo ALLDONE
