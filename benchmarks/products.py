"""How much of one DDPG iteration is its large matrix products, in float32 and in bfloat16.

An update with two hidden layers of width h at batch 128 computes ten (128 x h) by (h x h)
products: two in the target (μ′ and Q′ forward), three in the critic step (forward, the
backward's input and weight gradients), five in the actor step (μ and Q forward, Q's input
gradient only, μ's input and weight gradients). This script times one such product on its own
and the bare loop iteration of ``speed.py --impl micro`` in the same process, and prints which
share of the iteration the ten products alone would take (the product in thread CPU time,
best of 7; the iteration in wall-clock time, as ``speed.py`` measures it). The bfloat16 column sets
``torch.backends.mkldnn.matmul.fp32_precision = "bf16"`` (float32 tensors, bfloat16 arithmetic
inside the product; fast on CPUs with AMX) for the product only: it is not used anywhere else.

    .venv/bin/python benchmarks/products.py
"""

import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from speed import run_micro

PRODUCTS_PER_UPDATE = 10


def product_seconds(h: int, batch: int = 128, repeats: int = 7, n: int = 100) -> float:
    """Best-of-``repeats`` thread CPU seconds of one addmm (batch, h) x (h, h) + bias."""
    x, w, b = torch.randn(batch, h), torch.randn(h, h), torch.randn(h)
    for _ in range(10):
        torch.addmm(b, x, w.t())
    best = float("inf")
    for _ in range(repeats):
        start = time.thread_time()
        for _ in range(n):
            torch.addmm(b, x, w.t())
        best = min(best, (time.thread_time() - start) / n)
    return best


def main() -> None:
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    print(f"one thread, torch {torch.__version__}; times in microseconds (µs) or ms\n")
    print("| hidden | product fp32 µs | GFLOP/s | ten products ms | iteration ms "
          "| products share | product bf16 µs | bf16 speed-up |")  # fmt: skip
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for h in (64, 256, 512):
        fp32 = product_seconds(h)
        torch.backends.mkldnn.matmul.fp32_precision = "bf16"
        try:
            bf16 = product_seconds(h)
        finally:
            torch.backends.mkldnn.matmul.fp32_precision = "ieee"
        iteration = 1 / run_micro(h, 1, skip=200, steps=1000)
        ten = PRODUCTS_PER_UPDATE * fp32
        print(f"| {h}x{h} | {fp32 * 1e6:.0f} | {2 * 128 * h * h / fp32 / 1e9:.0f} | "
              f"{ten * 1e3:.2f} | {iteration * 1e3:.2f} | {ten / iteration:.0%} | "
              f"{bf16 * 1e6:.0f} | {fp32 / bf16:.1f}x |")  # fmt: skip


if __name__ == "__main__":
    main()
