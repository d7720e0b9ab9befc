"""The style-reward ceiling per condition before and after the fair style prior (issue 29, item 2).

For a policy that moves exactly as the expert under each condition c, the LSGAN optimum is D*(c) = (P_E - P_A) /
(P_E + P_A) with P_E(c) the share of c in the expert batches and P_A(c) its share among the common group's stepping
samples (the env's gait sampling), so the best r^s is 1 - 0.25 (D* - 1)^2 (`legged_gait.algo.style_prior`). Printed
per gait (conditions, min / median / max): with the expert drawn uniformly over the clips (``expert_weighting:
clips``, the behaviour before), with the expert dataset of the config (``policy``, the default: the policy's
frequencies) as computed, and as measured from ``--draws`` expert samples of its `MotionDataset.sample_index`.
``--train-steps N``: also the mean r^s per condition of two discriminators trained against a perfect imitation
(expert transitions drawn with P_A), one per weighting: what a trained D makes of the prior.

    PYTHONPATH=. python tools/style_prior_ceiling.py          # the go1_gaits task's defaults, committed dataset
    PYTHONPATH=. python tools/style_prior_ceiling.py --train-steps 1000 --hidden 256 128
    PYTHONPATH=. python tools/style_prior_ceiling.py algorithm.camp.dataset_subset=paper env.gait.common_gaits=[trot]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

import numpy as np
import torch

from legged_gait.algo.camp import (
    ConditionalDiscriminator,
    DiscriminatorTrainer,
    condition_key,
    style_reward,
    style_reward_ceiling,
)
from legged_gait.algo.config import CAMPCfg
from legged_gait.algo.style_prior import ceiling_summary, ceiling_table, expert_dataset, policy_condition_probs
from legged_gait.envs.mdp.gait import GaitCfg
from legged_gait.tasks import DEFAULT_TASK, task_configs


def measure(
    overrides: list[str], draws: int, seed: int, train_steps: int = 0, batch_size: int = 512, hidden=None
) -> dict:
    """Ceiling rows and summaries of the task config with ``overrides``; with ``train_steps``, also the r^s per
    condition of discriminators trained with either weighting (:func:`trained_style_rewards`)."""
    env_cfg, train_cfg = task_configs(DEFAULT_TASK, overrides=overrides)
    camp = train_cfg.algorithm.camp
    dataset = expert_dataset(camp, env_cfg.gait)  # as CAMPPPO builds it (expert_weighting of the config)
    probs = policy_condition_probs(env_cfg.gait, dataset.conditions)
    torch.manual_seed(seed)
    counts = torch.zeros(len(dataset.conditions), dtype=torch.long)
    for start in range(0, draws, 1_000_000):
        idx = dataset.sample_index(min(1_000_000, draws - start))
        counts += torch.bincount(dataset.condition_index[idx], minlength=len(dataset.conditions))
    sampled = counts.double().numpy() / max(draws, 1)
    rows = ceiling_table(dataset, probs)
    row_of = {condition_key(c): m for m, c in enumerate(dataset.conditions)}
    for row in rows:
        m = row_of.get(row["cond"])
        pe = 0.0 if m is None else float(sampled[m])
        row["ceiling_sampled"] = float(style_reward_ceiling([pe], [row["p_policy"]])[0])
    trained = {}
    if train_steps > 0:
        hidden = list(hidden or camp.hidden_dims)
        for weighting in ("clips", "policy"):
            reward = trained_style_rewards(camp, env_cfg.gait, weighting, train_steps, batch_size, hidden, seed)
            for row in rows:
                m = row_of.get(row["cond"])
                row[f"trained_{weighting}"] = float("nan") if m is None else float(reward[m])
            trained[weighting] = ceiling_summary(rows, f"trained_{weighting}")
    return {
        "dataset": str(dataset.path),
        "trained": trained,
        "train_steps": train_steps,
        "batch_size": batch_size,
        "hidden_dims": hidden,
        "subset": camp.dataset_subset,
        "expert_weighting": camp.expert_weighting,
        "draws": draws,
        "rows": rows,
        "before": ceiling_summary(rows, "ceiling_clips"),
        "after": ceiling_summary(rows, "ceiling"),
        "after_sampled": ceiling_summary(rows, "ceiling_sampled"),
    }


def trained_style_rewards(
    camp: CAMPCfg, gait_cfg: GaitCfg, weighting: str, steps: int, batch_size: int, hidden: list[int], seed: int
) -> np.ndarray:
    """(M,) mean r^s per dataset condition of a discriminator trained ``steps`` steps (`DiscriminatorTrainer` with
    ``camp``'s optimizer and penalty) on expert batches of ``weighting`` against a perfect imitation: "policy"
    batches that are expert transitions drawn with the policy's condition frequencies P_A. Within a condition the
    two are the same transitions, so all D can learn is the condition prior."""
    torch.manual_seed(seed)
    expert = expert_dataset(dataclasses.replace(camp, expert_weighting=weighting), gait_cfg)
    imitation = expert_dataset(dataclasses.replace(camp, expert_weighting="policy"), gait_cfg)
    dims = (expert.state_dim, expert.cond_dim)
    disc = ConditionalDiscriminator(*dims, hidden, camp.activation, camp.state_normalization)
    trainer = DiscriminatorTrainer(
        disc,
        camp.learning_rate,
        camp.weight_decay,
        camp.logit_weight_decay,
        camp.grad_penalty_coef,
        grad_penalty_condition=camp.grad_penalty_condition,
    )
    for _ in range(steps):
        trainer.step(expert.sample(batch_size), imitation.sample(batch_size))
    disc.eval()
    with torch.no_grad():
        reward = style_reward(disc(*expert.transitions))
    m = len(expert.conditions)
    total = torch.zeros(m, dtype=torch.float64).index_add_(0, expert.condition_index, reward.double())
    return (total / torch.bincount(expert.condition_index, minlength=m).double()).numpy()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("overrides", nargs="*", help="task config overrides (env.* or train keys)")
    parser.add_argument("--draws", type=int, default=4_000_000, help="expert samples for the measured column")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--train-steps", type=int, default=0, help="also train discriminators this many steps")
    parser.add_argument("--batch-size", type=int, default=512, help="expert and policy samples per step")
    parser.add_argument("--hidden", type=int, nargs="+", default=None, help="D's hidden sizes (default: the config's)")
    parser.add_argument("--json", action="store_true", help="print the rows and summaries as JSON")
    args = parser.parse_args(argv)
    result = measure(args.overrides, args.draws, args.seed, args.train_steps, args.batch_size, args.hidden)
    if args.json:
        json.dump(result, sys.stdout, indent=1)
        print()
        return 0
    print(
        f"style reward ceiling per condition, {result['dataset']} ({result['subset']} clips), "
        f"expert_weighting {result['expert_weighting']}"
    )
    head = f"{result['expert_weighting']}: min / median / max"
    print(f"{'gait':<6} {'n':>3}   {'clips: min / median / max':<27} {head:<28} sampled")
    for gait, (n, *before) in result["before"].items():
        after, sampled = result["after"][gait][1:], result["after_sampled"][gait][1:]
        fmt = " / ".join
        print(
            f"{gait:<6} {n:>3}   {fmt(f'{v:.2f}' for v in before):<27} {fmt(f'{v:.2f}' for v in after):<28} "
            f"{fmt(f'{v:.3f}' for v in sampled)}"
        )
    print(f"(sampled: {result['draws']} expert draws of MotionDataset.sample_index)")
    if result["trained"]:
        print(
            f"\nmean r^s per condition of a trained D against a perfect imitation ({result['train_steps']} steps, "
            f"batch {result['batch_size']}, hidden {result['hidden_dims']}): min / median / max"
        )
        print(f"{'gait':<6} {'clips':<22} policy")
        for gait, (_, *clips) in result["trained"]["clips"].items():
            policy = result["trained"]["policy"][gait][1:]
            print(f"{gait:<6} {' / '.join(f'{v:.2f}' for v in clips):<22} {' / '.join(f'{v:.2f}' for v in policy)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
