"""One result of the results book: its evolves, comparisons and ablation, then its tables and figures.

    python recipes/reproduce.py result=taxi
    python recipes/reproduce.py result=blackjack out=/tmp/bj work=/tmp/bj-work \
        "extra.evolve=['gp.pop=4','gp.generations=1','algo.frames=4096']" "extra.compare=['seeds=2']"

``conf/result/<name>.yaml`` lists the stages as overrides of ``recipes/evolve.py`` and
``recipes/compare.py`` (``compare``, ``dqn``, ``sb3_dqn``: PPO, our DQN, SB3's DQN); each is composed
here like those recipes' configs, run by ``revolverl.api.reproduce.reproduce`` in ``work``
(resumable), and its small text files go to ``out`` (default ``docs/results/<name>/``) with
``tables.md``, ``tables.json`` and the PNGs.
"""

from pathlib import Path

import hydra
from _common import run_cleanly
from hydra import compose
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from revolverl.api.reproduce import ResultPlan, reproduce

SB3_EXTRA = {"frames": "algo.frames", "seeds": "seeds", "eval_episodes": "eval_episodes"}  # extra.sb3_dqn's keys


def stage(recipe: str, overrides: list[str], **top) -> dict:
    """The plain config ``recipes/<recipe>.py`` would run with these overrides (no tracking)."""
    cfg = OmegaConf.to_container(
        compose(config_name=recipe, overrides=[*overrides, "logger.mode=disabled"]), resolve=True
    )
    return {**cfg, **top}


def plan(cfg: DictConfig) -> ResultPlan:
    r, extra = cfg.result, cfg.extra
    env = [f"env={r.env}"]
    evolve = [*env, *r.get("evolve", []), *extra.evolve]
    command = " ".join(["python recipes/reproduce.py", *HydraConfig.get().overrides.task])
    meta = OmegaConf.to_container(r, resolve=True) | {"command": command}
    p = ResultPlan(
        r.name,
        Path(cfg.out),
        Path(cfg.work),
        meta=meta,
        evolved=r.get("evolved", "best"),
        labels=dict(r.get("labels") or {}),
        bounds=tuple(r.bounds) if r.get("bounds") else None,
        evolved_from=Path(cfg.out).parent / r.evolved_from if r.get("evolved_from") else None,
    )
    p.evolves = {int(s): stage("config", [*evolve, f"seed={s}"]) for s in r.get("gp_seeds", [])}
    for name in ("compare", "dqn", "sb3_dqn"):
        if r.get(name):
            over = [*env, *r[name].overrides, *extra.compare]
            if name == "sb3_dqn":  # extra.sb3_dqn.<key>: SB3's DQN alone, after extra.compare
                over += [f"{SB3_EXTRA[k]}={v}" for k, v in extra.sb3_dqn.items() if v is not None]
            setattr(p, name, stage("compare", over, rewards=list(r[name].rewards)))
    if r.get("ablation"):
        a = r.ablation
        base = [*env, *a.evolve, *extra.evolve]
        p.ablation = {
            m: {int(s): stage("config", [*base, f"fitness.mode={m}", f"seed={s}"]) for s in a.gp_seeds} for m in a.modes
        }
    return p


@hydra.main(version_base=None, config_path="../conf", config_name="reproduce")
def main(cfg: DictConfig) -> None:
    paths = run_cleanly(lambda: reproduce(plan(cfg), progress=bool(cfg.progress)))
    print("\n".join(f"-> {p}" for p in paths))


if __name__ == "__main__":
    main()
