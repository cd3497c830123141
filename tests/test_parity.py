"""bench/bench_parity.py: its table, and the experiments' patches (bench/_parity_experiments.py; fast: no training)."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import sys
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))  # the bench imports its helper modules as a script does
_spec = importlib.util.spec_from_file_location("bench_parity", ROOT / "bench" / "bench_parity.py")
parity = importlib.util.module_from_spec(_spec)
sys.modules["bench_parity"] = parity  # its dataclass looks its module up
_spec.loader.exec_module(parity)


def test_summary_table_and_the_parity_table(tmp_path):
    out = tmp_path / "swimmer"
    runs = (("sb3", [1.6, 1.7, 1.65]), ("ours", [-0.2, 0.0, -0.8]), ("ours_normal", [1.8, 1.9, 1.85]))
    for variant, values in runs:
        for seed, v in zip((700, 701, 702), values, strict=True):
            rec = parity.Record(variant=variant, seed=seed, task="swimmer", frames=50_000, F_post=v,
                                F_post_sampled=v / 2, F_train=1.0, final_std=[0.5, 0.7])  # fmt: skip
            path = out / "runs" / variant / f"seed{seed}.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(vars(rec)))
    summary = parity.summarize(out)
    rows = summary["variants"]
    assert list(rows) == ["sb3", "ours", "ours_normal"]
    assert rows["ours"]["p_vs_sb3"] == pytest.approx(0.1)  # 3 against 3, every ours below every sb3
    assert rows["ours"]["F_post_mean"] == pytest.approx(-1.0 / 3)
    assert "| `ours` | 700: -0.20, 701: 0.00, 702: -0.80 | -0.33 |" in (out / "summary.md").read_text()
    # the table over task folders: p = 0.1 is the smallest of 3 against 3, so not a verdict of "worse"
    table = parity.parity_table(tmp_path, min_seeds=3).read_text()
    assert (
        "| swimmer | 50,000 | `ours` | 3 / 3 | 1.65 ± 0.05 | -0.333 ± 0.42 | -1.98 | 0.1 | not distinguishable |"
        in table
    )
    # two learners against SB3: each its own row and its own p against sb3 (0.1, the other way round)
    both = parity.parity_table(tmp_path, ours=["ours", "ours_normal"], min_seeds=3).read_text()
    assert "| swimmer | 50,000 | `ours_normal` | 3 / 3 | 1.65 ± 0.05 | 1.85 ± 0.05 | +0.2 | 0.1 |" in both
    assert "`ours`, `ours_normal` against `sb3`" in both and "| `ours` | 3 / 3 | 1.65" in both
    unfinished = parity.parity_table(tmp_path).read_text()  # 3 seeds, below the default 5
    assert "| swimmer | 50,000 | `ours` | 3 / 3 | not finished: fewer than 5 seeds |" in unfinished


def test_clipped_loc_greedy():
    from revolverl.rl import networks

    loc, scale, low, high = torch.tensor([[0.5, 3.0, -2.0]]), torch.ones(1, 3), -2 * torch.ones(3), 2 * torch.ones(3)
    assert torch.allclose(networks.action_dist(0, loc, scale, low, high).deterministic_sample, 2 * torch.tanh(loc))
    with parity.clipped_loc_greedy():
        greedy = networks.action_dist(0, loc, scale, low, high).deterministic_sample
    assert torch.allclose(greedy, torch.tensor([[1.0, 2.0, -2.0]]))  # 2 * clip(loc, -1, 1)


@pytest.mark.parametrize("budget", ["table_50k", "table_200k"])
def test_the_committed_parity_tables_recompute_from_their_records(tmp_path, budget):
    """docs/results/ppo_parity/<budget>/table.md (and each task's summary) from the per-seed records alone."""
    src = ROOT / "docs/results/ppo_parity" / budget
    committed = (src / "table.md").read_text()
    learners = re.findall(r"`([^`]+)`", committed.splitlines()[0].split(" against ")[0])
    dst = tmp_path / budget
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.png", "summary.*", "table.md"))
    for task in sorted(p for p in dst.iterdir() if p.is_dir()):
        summary = parity.summarize(task)
        assert summary["variants"] == json.loads((src / task.name / "summary.json").read_text())["variants"]
    assert learners, committed.splitlines()[0]
    assert parity.parity_table(dst, ours=learners).read_text() == committed
