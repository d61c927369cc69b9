#!/usr/bin/env bash
# The prepared GPU check of issues 3 and 5 (CUDA training paths, learner updates/s on CUDA against the
# same machine's CPU), for a machine whose Python already has torch with CUDA but no Stable-Baselines3.
#
#   make device-wheels                 # here, once: SB3 and Gymnasium wheels into .whl/ (git-ignored)
#   bash benchmarks/device/check.sh    # there, from the repository root, .whl/ carried along
#
# Writes its reports to $OUT (default /tmp/device-check): environment.txt, cuda_tests.txt,
# learner_cuda.txt, learner_cpu.txt. Not yet run on a GPU; the CPU dry run (DEVICE=cpu) took 35 s here.
set -uo pipefail
OUT=${OUT:-/tmp/device-check}
DEVICE=${DEVICE:-cuda}
PYTHON=${PYTHON:-python3}
mkdir -p "$OUT"
if [ -d .whl ] && ls .whl/*.whl >/dev/null 2>&1; then
  "$PYTHON" -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target /tmp/site .whl/*.whl || exit 1
  export PYTHONPATH=/tmp/site
fi
export PYTHONPATH="${PYTHONPATH:+$PYTHONPATH:}$PWD:$PWD/envs" PYTHONUNBUFFERED=1 WANDB_MODE=offline MPLBACKEND=Agg

{
  date -u
  "$PYTHON" -c "import torch, stable_baselines3, gymnasium; print('torch', torch.__version__, 'cuda', torch.cuda.is_available(), torch.cuda.get_device_name(0) if torch.cuda.is_available() else ''); print('sb3', stable_baselines3.__version__, 'gymnasium', gymnasium.__version__)"
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv 2>/dev/null || echo "no nvidia-smi"
  nproc
} 2>&1 | tee "$OUT/environment.txt"

if [ "$DEVICE" = cuda ] && ! "$PYTHON" -c "import torch, sys; sys.exit(not torch.cuda.is_available())"; then
  echo "torch sees no CUDA device: nothing to check (DEVICE=cpu runs the CPU parts)" | tee -a "$OUT/environment.txt"
  exit 2
fi

status=0
# Every algorithm learns on CUDA, saves, and loads on the CPU with the same predictions (tests/test_algo_api.py).
"$PYTHON" -m pytest -q -p no:cacheprovider tests/test_algo_api.py -k "cuda or save_load" 2>&1 | tee "$OUT/cuda_tests.txt" || status=1
# One gradient step of each learner, then the same on this machine's CPU for the ratio.
"$PYTHON" benchmarks/bench_learner.py --device "$DEVICE" --rounds 5 --steps 20 --warmup 20 2>&1 | tee "$OUT/learner_$DEVICE.txt" || status=1
"$PYTHON" benchmarks/bench_learner.py --device cpu --threads 0 --rounds 3 --steps 5 --warmup 5 2>&1 | tee "$OUT/learner_cpu.txt" || status=1
exit $status
