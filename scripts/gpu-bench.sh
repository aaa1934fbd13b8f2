#!/usr/bin/env bash
# The prepared GPU benchmark: checks CPU/GPU parity, then times every size, in one run of a
# few minutes on a bare Linux machine with an NVIDIA GPU.
#
# Build here first (the device machine has no Rust toolchain):
#   cargo build --release && cargo test --release --no-run --test gpu_parity
#   mkdir -p .bench && cp target/release/swarf .bench/ && \
#     cp "$(ls -t target/release/deps/gpu_parity-* | grep -v '\.d$' | head -1)" .bench/gpu_parity
# If the machine has no Vulkan loader (ldconfig -p | grep libvulkan prints nothing), download
# the loader packages once into .gl/ (see the device notes) and carry .gl and .bench.
set -uo pipefail
cd "$(dirname "$0")/.."
if ! ldconfig -p 2>/dev/null | grep -q libvulkan.so.1; then
  for f in .gl/*.deb; do dpkg -x "$f" /; done
  ldconfig
fi
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -e /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ]; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/xdg}"; mkdir -p "$XDG_RUNTIME_DIR"
OUT="${OUT:-bench-out}"; mkdir -p "$OUT"
BIN="${BIN:-.bench/swarf}"
PARITY="${PARITY:-.bench/gpu_parity}"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/gpu.txt" 2>&1 || true
echo "== parity" | tee "$OUT/bench.txt"
"$PARITY" --nocapture --test-threads=1 2>&1 | grep -E "displacement|test result|panicked" | tee -a "$OUT/bench.txt"
echo "== bench --gpu" | tee -a "$OUT/bench.txt"
"$BIN" bench --gpu --sizes all --steps 200 2>&1 | tee -a "$OUT/bench.txt"
echo "== bench --ui (the workbench headless, frames per second while the cut plays)" | tee -a "$OUT/bench.txt"
"$BIN" bench --ui --frames 300 2>&1 | grep -v " INFO " | tee -a "$OUT/bench.txt"
