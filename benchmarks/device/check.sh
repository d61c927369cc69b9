#!/usr/bin/env bash
# The prepared GPU check of issues 3 and 5 (CUDA training paths, learner updates/s on CUDA against the
# same machine's CPU), for a machine whose Python already has torch with CUDA but no Stable-Baselines3.
#
#   make device-wheels                 # here, once: SB3 and Gymnasium wheels into .whl/ (git-ignored)
#   bash benchmarks/device/check.sh    # there, from the repository root, .whl/ carried along
#
# Writes its reports to $OUT (default /tmp/device-check): environment.txt, cuda_tests.txt,
# learner_cuda.txt, learner_cpu.txt, learner_shipped_$DEVICE.txt (hidden 64, the zoo configs' size) and
# compiled_$DEVICE.txt (compile_networks=True against eager training slots, benchmarks/bench_ab.py, needs
# PyYAML). Not yet run on a GPU.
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
"$PYTHON" -m benchmarks.bench_learner --device "$DEVICE" --rounds 5 --steps 20 --warmup 20 2>&1 | tee "$OUT/learner_$DEVICE.txt" || status=1
"$PYTHON" -m benchmarks.bench_learner --device cpu --threads 0 --rounds 3 --steps 5 --warmup 5 2>&1 | tee "$OUT/learner_cpu.txt" || status=1
# The zoo configs' hidden size, and the compiled networks against eager ones in training slots on this device.
"$PYTHON" -m benchmarks.bench_learner --device "$DEVICE" --hidden 64 --rounds 5 --steps 20 --warmup 20 2>&1 | tee "$OUT/learner_shipped_$DEVICE.txt" || status=1
if "$PYTHON" -c "import yaml" 2>/dev/null; then
  "$PYTHON" -m benchmarks.bench_ab --algo hmcd --baseline-tree . --slots "${AB_SLOTS:-200}" --warmup 20 --repeats 1 \
    --baseline-params device="'$DEVICE'" --candidate-params device="'$DEVICE'" compile_networks=True 2>&1 | tee "$OUT/compiled_$DEVICE.txt" || status=1
else
  echo "no PyYAML: bench_ab (the compiled path) skipped" | tee "$OUT/compiled_$DEVICE.txt"
fi
exit $status
