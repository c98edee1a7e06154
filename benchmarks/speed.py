"""Environment steps per second of DDPG on Pendulum-v1, one update per step, batch 128.

Compares, for several hidden sizes and on 1 and 2 torch threads:

* ``package``  -- ``ddpg_course.train`` with the default config (only the hidden sizes changed);
* ``sb3``      -- Stable-Baselines3's DDPG with the same hyperparameters;
* ``tutorial`` -- the original tutorial's loop (``tutorial_loop.py``: list buffer, per-sample
  ``torch.cat``, parameter-loop soft update);
* ``micro``    -- the tensor work of one loop iteration (an act forward at batch 1 and one
  update, as the package computes it) on preallocated random batches: no environment, no
  replay buffer, no bookkeeping.

Every measurement runs in a fresh subprocess (thread counts and the flush-denormal flag are
process-wide) and times a window of env steps that starts ``--skip`` updates after the first
update. Repeats are interleaved across rows, so slow spells on a shared machine hit all rows
alike; the table shows medians. Run from the repository root in the benchmark venv:

    .venv-bench/bin/python benchmarks/speed.py            # the full table (about 20 minutes)
    .venv-bench/bin/python benchmarks/speed.py --quick    # a rough table in a few minutes
"""

import argparse
import copy
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

EPISODE = 200  # Pendulum-v1's time limit; windows start and end at episode boundaries
IMPLEMENTATIONS = ("micro", "package", "sb3", "tutorial")
TARGETS = ((2, "sb3"), (2.5, "tutorial"))  # issue 2: package at least 2x SB3, 2.5x the tutorial


def window(first_update: int, skip: int, steps: int) -> tuple[int, int]:
    """Env steps (start, end) of the timed window: episode-aligned, ``skip`` updates in."""
    start = math.ceil((first_update + skip) / EPISODE) * EPISODE
    return start, start + steps


def rate(marks: dict[int, float], start: int, end: int) -> float:
    return (end - start) / (marks[end] - marks[start])


def run_package(hidden: int, threads: int, skip: int, steps: int) -> float:
    from ddpg_course import DDPGConfig, train

    cfg = DDPGConfig(hidden_sizes=(hidden, hidden), batch_size=128, threads=threads)
    start, end = window(max(cfg.warmup_steps, cfg.batch_size), skip, steps)
    marks = {}

    def stamp(agent, history):
        marks[history.episode_end_step[-1]] = time.perf_counter()

    train(cfg.replace(total_steps=end), progress=False, callback=stamp)
    return rate(marks, start, end)


def run_sb3(hidden: int, threads: int, skip: int, steps: int) -> float:
    import gymnasium as gym
    import numpy as np
    from stable_baselines3 import DDPG
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    from ddpg_course import DDPGConfig

    cfg = DDPGConfig(hidden_sizes=(hidden, hidden), batch_size=128)
    assert cfg.actor_lr == cfg.critic_lr, "SB3's DDPG has one learning rate for both networks"
    env = gym.make("Pendulum-v1")
    half_range = (env.action_space.high - env.action_space.low) / 2
    start, end = window(cfg.warmup_steps, skip, steps)
    marks = {}

    class Stamp(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps in (start, end):
                marks[self.num_timesteps] = time.perf_counter()
            return True

    model = DDPG(
        "MlpPolicy", env,
        learning_rate=cfg.critic_lr, buffer_size=cfg.buffer_size,
        learning_starts=cfg.warmup_steps, batch_size=cfg.batch_size, tau=cfg.tau,
        gamma=cfg.gamma, train_freq=1, gradient_steps=1,
        action_noise=NormalActionNoise(np.zeros(1), cfg.noise_scale * half_range),
        policy_kwargs={"net_arch": [hidden, hidden]}, seed=cfg.seed, device="cpu", verbose=0,
    )  # fmt: skip
    model.learn(total_timesteps=end, callback=Stamp())
    return rate(marks, start, end)


def run_tutorial(hidden: int, threads: int, skip: int, steps: int) -> float:
    sys.path.insert(0, str(Path(__file__).parent))
    import tutorial_loop

    start, end = window(128, skip, steps)  # it updates once the lists hold a batch
    marks = dict(tutorial_loop.train(hidden, num_hidden=2, total_steps=end))
    return rate(marks, start, end)


def run_micro(hidden: int, threads: int, skip: int, steps: int) -> float:
    """Iterations per second of the package's tensor work, with the least Python around it."""
    import gymnasium as gym
    import torch

    from ddpg_course import Actor, Critic, DDPGConfig

    cfg = DDPGConfig(hidden_sizes=(hidden, hidden), batch_size=128)
    torch.set_flush_denormal(True)  # as train() does
    env = gym.make("Pendulum-v1")
    obs_space, act_space = env.observation_space, env.action_space
    torch.manual_seed(0)
    actor = Actor(obs_space, act_space, cfg.hidden_sizes)
    critic = Critic(obs_space, act_space, cfg.hidden_sizes)
    actor_t = copy.deepcopy(actor).requires_grad_(False)
    critic_t = copy.deepcopy(critic).requires_grad_(False)
    actor_opt = torch.optim.Adam(actor.parameters(), cfg.actor_lr, fused=True)
    critic_opt = torch.optim.Adam(critic.parameters(), cfg.critic_lr, fused=True)
    pairs = [
        (list(t.parameters()), list(s.parameters()))
        for t, s in ((actor_t, actor), (critic_t, critic))
    ]
    obs_low = torch.as_tensor(obs_space.low)
    obs_high = torch.as_tensor(obs_space.high)
    B, K = cfg.batch_size, 16
    batches = [
        (
            obs_low + (obs_high - obs_low) * torch.rand(B, 3),
            4 * torch.rand(B, 1) - 2,
            -16 * torch.rand(B),
            obs_low + (obs_high - obs_low) * torch.rand(B, 3),
            torch.zeros(B),
        )
        for _ in range(K)
    ]
    one_obs = batches[0][0][:1]
    gamma, tau = cfg.gamma, cfg.tau

    def adam_step(optimizer):
        """The fused Adam kernel on the optimizer's own state: no Optimizer.step machinery."""
        group = optimizer.param_groups[0]
        params = group["params"]
        if not optimizer.state:  # the first step creates the state
            optimizer.step()
            return
        states = [optimizer.state[p] for p in params]
        steps = [s["step"] for s in states]
        torch._foreach_add_(steps, 1)
        torch._fused_adam_(
            params, [p.grad for p in params], [s["exp_avg"] for s in states],
            [s["exp_avg_sq"] for s in states], [], steps, amsgrad=False, lr=group["lr"],
            beta1=0.9, beta2=0.999, weight_decay=0.0, eps=1e-8, maximize=False,
        )  # fmt: skip

    def iteration(i):
        with torch.no_grad():
            actor(one_obs)
        obs, action, reward, next_obs, terminated = batches[i % K]
        with torch.no_grad():
            y = reward + gamma * (1 - terminated) * critic_t(next_obs, actor_t(next_obs))
        loss_q = ((critic(obs, action) - y) ** 2).mean()
        critic_opt.zero_grad(set_to_none=True)
        loss_q.backward()
        adam_step(critic_opt)
        critic.requires_grad_(False)
        loss_pi = -critic(obs, actor(obs)).mean()
        actor_opt.zero_grad(set_to_none=True)
        loss_pi.backward()
        adam_step(actor_opt)
        critic.requires_grad_(True)
        for target_params, params in pairs:
            torch._foreach_lerp_(target_params, params, tau)

    for i in range(skip):
        iteration(i)
    begin = time.perf_counter()
    for i in range(steps):
        iteration(i)
    return steps / (time.perf_counter() - begin)


def worker(job: dict) -> None:
    """Run one measurement and print its rate as JSON (the parent reads the last line)."""
    import torch

    torch.set_num_threads(job["threads"])  # each implementation's own setting comes after
    run = globals()[f"run_{job['impl']}"]
    value = run(job["hidden"], job["threads"], job["skip"], job["steps"])
    threads = torch.get_num_threads()
    if threads != job["threads"]:
        raise RuntimeError(f"{job['impl']} changed the thread count to {threads}")
    print(json.dumps({"rate": value}))


def measure(job: dict) -> float:
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    done = subprocess.run(
        [sys.executable, __file__, "--worker", json.dumps(job)],
        capture_output=True, text=True, env=env, check=False,
    )  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"{job} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])["rate"]


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"


def versions() -> str:
    import gymnasium
    import torch

    out = [f"torch {torch.__version__}", f"gymnasium {gymnasium.__version__}"]
    try:
        import stable_baselines3

        out.append(f"stable-baselines3 {stable_baselines3.__version__}")
    except ImportError:
        out.append("stable-baselines3 not installed")
    return ", ".join(out)


def table(results: dict, sizes, threads, impls) -> str:
    def med(impl, h, t):
        values = results.get((impl, h, t))
        return statistics.median(values) if values else float("nan")

    head = ["hidden", "threads"] + [f"{impl} /s" for impl in impls]
    ratio_of = [("package", "sb3"), ("package", "tutorial"), ("package", "micro")]
    ratio_of = [(a, b) for a, b in ratio_of if a in impls and b in impls]
    head += [f"{a} / {b}" for a, b in ratio_of]
    # What a target asks of the loop, as a fraction of the bare tensor work: above 100 %, no
    # change around the update can meet it, only a cheaper update.
    needs = [(factor, b) for factor, b in TARGETS if {"micro", b} <= set(impls)]
    head += [f"{factor}x {b} / micro" for factor, b in needs]
    rows = []
    for h in sizes:
        for t in threads:
            row = [f"{h}x{h}", str(t)] + [f"{med(impl, h, t):.0f}" for impl in impls]
            for a, b in ratio_of:
                r = med(a, h, t) / med(b, h, t)
                row.append(f"{r:.0%}" if b == "micro" else f"{r:.2f}x")
            row += [f"{factor * med(b, h, t) / med('micro', h, t):.0%}" for factor, b in needs]
            rows.append(row)
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = ["| " + " | ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) + " |"
             for r in [head, *rows]]  # fmt: skip
    lines.insert(1, "|" + "|".join("-" * (w + 1) + ":" for w in widths) + "|")
    return "\n".join(lines)


def main() -> None:
    from ddpg_course import DDPGConfig

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--sizes", type=int, nargs="+",
                        default=[DDPGConfig().hidden_sizes[0], 256, 512],
                        help="hidden layer widths (two layers each); default: package default, "
                        "256, 512")  # fmt: skip
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--impl", nargs="+", choices=IMPLEMENTATIONS, default=IMPLEMENTATIONS)
    parser.add_argument("--skip", type=int, default=500, help="updates before the window")
    parser.add_argument("--steps", type=int, default=2000, help="env steps timed (x200)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per row; median shown")
    parser.add_argument("--quick", action="store_true",
                        help="--skip 200 --steps 400 --repeats 1")  # fmt: skip
    args = parser.parse_args()
    if args.worker:
        worker(json.loads(args.worker))
        return
    if args.quick:
        args.skip, args.steps, args.repeats = 200, 400, 1
    if args.steps % EPISODE:
        parser.error(f"--steps must be a multiple of {EPISODE} (one Pendulum episode)")

    if max(args.threads) > 1 and os.getloadavg()[0] > 0.5:
        print(f"note: load average {os.getloadavg()[0]:.1f}; with other programs on the cores, "
              "multi-threaded rows can collapse (each parallel region waits for a descheduled "
              "thread)", file=sys.stderr)  # fmt: skip
    impls = [impl for impl in IMPLEMENTATIONS if impl in args.impl]
    jobs = [(impl, h, t) for h in args.sizes for t in args.threads for impl in impls]
    results: dict[tuple, list[float]] = {}
    load_before = os.getloadavg()
    began = time.time()
    for repeat in range(args.repeats):
        # Rotate the order each repeat so no row always runs right after the same neighbour.
        shift = repeat * len(impls) // max(args.repeats, 1)
        for impl, h, t in jobs[shift:] + jobs[:shift]:
            job = {"impl": impl, "hidden": h, "threads": t, "skip": args.skip, "steps": args.steps}
            value = measure(job)
            results.setdefault((impl, h, t), []).append(value)
            print(f"  [{repeat + 1}/{args.repeats}] {impl:8} {h}x{h} {t} thread(s): "
                  f"{value:7.1f}/s", file=sys.stderr, flush=True)  # fmt: skip
    load_after = os.getloadavg()

    print(f"DDPG on Pendulum-v1, env steps/s with one update per step, batch 128 "
          f"(micro: loop iterations/s); median of {args.repeats}, "
          f"{args.steps} steps timed after {args.skip} updates")  # fmt: skip
    print(f"machine: {machine()}; {versions()}")
    print(f"load average (1 min): {load_before[0]:.1f} before, {load_after[0]:.1f} after; "
          f"took {time.time() - began:.0f} s")  # fmt: skip
    print()
    print(table(results, args.sizes, args.threads, impls))


if __name__ == "__main__":
    main()
