"""On-policy grasp data: the planner's own choices, labelled by the same dynamic episode.

Uniformly sampled actions rarely show the DGQNN the mistakes it makes: the candidates it
ranks first but that fail. After a first model, a *round* of on-policy data puts new training
objects on the table and, for each, draws the planner's candidates in the constraint set C,
scores them with that model and executes

* its ``n_top`` best candidates (``policy = "top"``, ``rank`` 0, 1, ...): the hard examples,
  whose false positives the next model learns from, and
* ``grasps_per_object - n_top`` explored ones (``policy = "explore"``): with ``explore = "uniform"``
  uniformly random candidates of C; with ``explore = "elite"`` actions drawn near the best ones, from
  the Gaussian fitted to the model's ``n_elite`` best candidates (the cross-entropy method's sampling
  step, :meth:`~dyngrasp.plan.planner.Planner.around`) and kept where they are in C, so that the data
  concentrate where the planner acts (random candidates of C fill in where too few are),

with the labelled gesture (as in the uniform data), the same randomisation and the same
episode. Rows record their ``round``, ``policy``, ``rank`` and the model's ``predicted``
score. A round is an ordinary sharded, resumable dataset (:func:`dyngrasp.datasets.dataset.generate`)
whose configuration, and so its hash, includes the model checkpoint's sha256: a new model
is a new round. Object ``i`` of a round draws everything from ``default_rng([seed, i])``
and grasp ``j`` from ``default_rng([seed, i, j + 1])``, so a round is reproducible from its
seed and model, whatever the number of workers. Object ids are offset by ``id_offset`` so
they never collide with the uniform set's.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from dyngrasp.datasets.dataset import (GenConfig, generate, grasp_row, load, object_record,
    physics_state, place_sample)
from dyngrasp.infra.io import file_sha256
from dyngrasp.infra.metrics import wilson_interval
from dyngrasp.infra.rng import EXPLORE, POLICY, grasp_key, stream
from dyngrasp.learn.checkpoints import save_checkpoint
from dyngrasp.learn.inputs import grasp_arrays
from dyngrasp.learn.schedule import TrainConfig
from dyngrasp.learn.training import GraspData, train_dgqnn
from dyngrasp.sim.episode.cpu import Randomization, run_episode
from dyngrasp.plan.planner import Planner, PlannerConfig, PlanningError

ID_OFFSET = 1_000_000
"""Object ids of round r start at r * ID_OFFSET (the uniform set's ids are below it)."""
EXPLORE_POLICIES = ("uniform", "elite")
"""How a round explores beside its top candidates (module docstring)."""
ELITE_DRAWS = 10
"""Actions drawn near the elite per explored grasp (the first of them in C are executed)."""


def round_config(base: GenConfig, checkpoint: str | Path, round_index: int, n_objects: int, seed: int,
                 n_top: int, n_candidates: int = 1000, explore: str = "uniform", n_elite: int = 25) -> GenConfig:
    """The dataset configuration of on-policy round ``round_index`` (>= 1) with the DGQNN of
    ``checkpoint``: ``base`` (the uniform set's) with its own objects, seed and policy; ``explore``
    one of :data:`EXPLORE_POLICIES`, ``n_elite`` the best candidates the elite Gaussian is fitted to."""
    if isinstance(round_index, bool) or not isinstance(round_index, (int, np.integer)) or round_index < 1:
        raise ValueError(f"on-policy rounds are numbered from 1, got {round_index!r}")
    if isinstance(n_top, bool) or not isinstance(n_top, (int, np.integer)) or not 0 <= n_top <= base.grasps_per_object:
        raise ValueError(f"n_top must be in [0, grasps_per_object = {base.grasps_per_object}], got {n_top!r}")
    if explore not in EXPLORE_POLICIES:
        raise ValueError(f"on-policy explore must be one of {', '.join(EXPLORE_POLICIES)}, got {explore!r}")
    if isinstance(n_elite, bool) or not isinstance(n_elite, (int, np.integer)) or not 2 <= n_elite <= n_candidates:
        raise ValueError(f"on-policy n_elite must be an integer in [2, n_candidates = {n_candidates}], got {n_elite!r}")
    checkpoint = Path(checkpoint)
    if not checkpoint.is_file():
        raise FileNotFoundError(f"on-policy round {round_index}: checkpoint not found: {checkpoint}")
    policy = {"round": int(round_index), "dgqnn": str(checkpoint), "dgqnn_sha256": file_sha256(checkpoint),
              "n_top": int(n_top), "n_candidates": int(n_candidates), "id_offset": int(round_index) * ID_OFFSET,
              "explore": str(explore), "n_elite": int(n_elite)}
    return replace(base, kind="grasp", n_objects=int(n_objects), seed=int(seed), policy=policy,
                   balance_gestures=False)


_PLANNER: dict = {}


def _planner(cfg: GenConfig) -> Planner:
    """The policy's planner, loaded once per process (checked against the recorded sha256)."""
    pol = cfg.policy
    key = (pol["dgqnn"], pol["dgqnn_sha256"])
    if key not in _PLANNER:
        if file_sha256(pol["dgqnn"]) != pol["dgqnn_sha256"]:
            raise RuntimeError(f"{pol['dgqnn']} changed since the round was configured")
        import torch

        torch.set_num_threads(1)
        _PLANNER.clear()
        _PLANNER[key] = Planner.from_checkpoints(
            None, pol["dgqnn"], camera=cfg.scene.camera,
            config=PlannerConfig(n_candidates=pol["n_candidates"], action_space=cfg.action_space))
    return _PLANNER[key]


def policy_rows(cfg: GenConfig, i: int) -> list[dict]:
    """The rows of object ``i`` of an on-policy round (module level: workers pickle it)."""
    pol = cfg.policy
    ps = place_sample(cfg, i)
    obj, sc, data, label = ps.obj, ps.scene, ps.data, ps.label
    pl = _planner(cfg)
    try:  # the planner's own view of the same depth image
        images, est, gesture, _, occ, _ = pl.observe(ps.depth, gesture=label)
        cand, _ = pl.candidates(stream(cfg.seed, i, POLICY), est, gesture, occ)
    except PlanningError:
        return []  # nothing perceived, or nothing in C: the planner would not grasp it either
    scores = pl.score(images, cand, est.phi0, gesture)
    order = np.argsort(-scores, kind="stable")
    n_top = min(pol["n_top"], len(cand))
    n_explore = cfg.grasps_per_object - n_top
    e_rng = stream(cfg.seed, i, POLICY, EXPLORE)
    # (policy, action, model score, rank): the top candidates, then the explored ones
    picks = [("top", cand[k], float(scores[k]), r) for r, k in enumerate(order[:n_top])]
    if pol.get("explore", "uniform") == "elite" and n_explore:
        elite = cand[order[:pol["n_elite"]]]
        u = pl.around(e_rng, elite, est.phi0, gesture, ELITE_DRAWS * n_explore)
        u = u[pl.feasible(u, est.centroid, gesture, occ)][:n_explore]
        if len(u):
            s = pl.score(images, u, est.phi0, gesture)
            picks += [("explore", u[r], float(s[r]), r) for r in range(len(u))]
    rest = order[n_top:]
    n_random = min(n_explore - (len(picks) - n_top), len(rest))
    if n_random > 0:  # uniform exploration, or filling in where too few elite draws are in C
        picks += [("explore", cand[k], float(scores[k]), len(picks) - n_top + r)
                  for r, k in enumerate(e_rng.choice(rest, n_random, replace=False))]
    oid = pol["id_offset"] + i
    base = {**object_record(obj, oid, label, data, ps.pooled, ps.canonical, est, ps.sigma, cfg.seed),
            "round": pol["round"]}
    state = physics_state(sc, data)
    rows = []
    for j, (policy, u, predicted, rank) in enumerate(picks):
        g_rng = stream(cfg.seed, i, grasp_key(j))
        rnd = Randomization.draw(g_rng, cfg.randomization)
        res = run_episode(sc, state, est.centroid, label, u, g_rng, cfg.episode, rnd).as_row()
        rows.append(grasp_row(oid * cfg.grasps_per_object + j, j, base, u, est.phi0, rnd, res,
                              {"policy": policy, "rank": rank, "predicted": predicted}))
    return rows


def generate_round(cfg: GenConfig, out: str | Path, n_workers: int = 0, progress: bool = True,
                   executor=None) -> dict:
    """Generate (or resume) an on-policy round into ``out``; returns its manifest.
    ``executor``: where (:class:`dyngrasp.infra.executors.ExecutorConfig`; default ``n_workers`` local
    processes)."""
    if not cfg.policy:
        raise ValueError("generate_round needs a GenConfig with a policy (round_config)")
    return generate(cfg, out, n_workers=n_workers, progress=progress, object_rows=policy_rows, executor=executor)


@dataclass
class Rounds:
    """What :func:`run_rounds` gives back."""

    model: object  # the DGQNN after the last round (the round-0 model when there are no rounds)
    history: pd.DataFrame  # its training history
    wall_s: float  # its training wall time [s]
    rows: list[dict]  # per round: objects, rows, first-choice / top / explore success, timings, scores
    frames: list[pd.DataFrame]  # per round: its rows as loaded (``columns``)


def run_rounds(base: GenConfig, data: GraspData, train_cfg: TrainConfig, model, history: pd.DataFrame,
               checkpoint: str | Path, wall_s: float, rounds: int, n_objects: int, seed: int, n_top: int,
               grasps_per_object: int, out_dir: str | Path, ablation_dir: str | Path, columns: list[str],
               executor=None, explore: str = "uniform", n_elite: int = 25) -> Rounds:
    """The on-policy rounds of the DGQNN stage: round ``r`` (1 .. ``rounds``) is generated with
    the model of the round before (``checkpoint`` for round 1) into ``out_dir/round-r``; the
    DGQNN is then re-trained (``train_cfg``) on the uniform training split of ``data`` plus
    every round's rows so far, and saved as ``ablation_dir/onpolicy_round{r}.pt``.

    Round ``r`` has ``n_objects`` new objects from seed ``seed + r - 1`` and executes
    ``grasps_per_object`` grasps of each, the ``n_top`` best of the model's candidates among them and
    the rest explored as ``explore`` says (``n_elite``: :func:`round_config`). ``base`` is the uniform set's configuration, ``model``, ``history``
    and ``wall_s`` the round-0 model, its history and training time (returned as they are when
    ``rounds`` is 0); ``columns``: the dataset columns loaded of each round; ``executor``: where
    the rounds' shards run (:func:`generate_round`).

    Each round's summary row: its objects and rows, the success of the previous model's first
    choices (rank 0; with their number and successes, for an interval), of its top and explore grasps, the mean predicted score of its first
    choices, the generation and re-training times [s], and the re-trained model's validation
    and test ROC AUC and average precision on the uniform data (:meth:`GraspData.lever_row`).
    """
    view = train_cfg.view_cell_m
    prev = checkpoint
    rows, frames = [], []
    for r in range(1, int(rounds) + 1):
        rcfg = round_config(base, prev, r, int(n_objects), int(seed) + r - 1, int(n_top), explore=explore,
                            n_elite=int(n_elite))
        rcfg = replace(rcfg, grasps_per_object=int(grasps_per_object))
        t0 = time.perf_counter()
        generate_round(rcfg, Path(out_dir) / f"round-{r}", executor=executor)
        gen_wall = time.perf_counter() - t0
        rdf = load(Path(out_dir) / f"round-{r}", columns=list(columns))
        frames.append(rdf)
        top, exp = rdf[rdf["policy"] == "top"], rdf[rdf["policy"] == "explore"]
        first = top[top["rank"] == 0]
        allop = pd.concat(frames, ignore_index=True)
        t0 = time.perf_counter()
        model, history = train_dgqnn(*data.split_inputs(view, grasp_arrays(allop, view)), train_cfg,
                                     desc=f"DGQNN after round {r}")
        wall_s = time.perf_counter() - t0
        ckpt = Path(ablation_dir) / f"onpolicy_round{r}.pt"
        save_checkpoint(ckpt, model, train_cfg, {"rounds": r, "onpolicy_rows": len(allop)})
        rows.append({"round": r, "objects": int(rdf["object_id"].nunique()), "rows": len(rdf),
                     "first_choice_success": float(first["success"].mean()) if len(first) else float("nan"),
                     "first_choice_n": len(first), "first_choice_successes": int(first["success"].sum()),
                     "top_success": float(top["success"].mean()) if len(top) else float("nan"),
                     "explore_success": float(exp["success"].mean()) if len(exp) else float("nan"),
                     "first_choice_predicted": float(first["predicted"].mean()) if len(first) else float("nan"),
                     "generation_s": gen_wall, "retrain_s": time.perf_counter() - t0,
                     **{k: v for k, v in data.lever_row(model, view, 0.0).items() if k != "train s"}})
        prev = ckpt
    return Rounds(model, history, wall_s, rows, frames)


def _interval_text(ci) -> str:
    return f"[{100 * ci[0]:.1f}, {100 * ci[1]:.1f}] %" if ci else ""


def first_choice_sentence(rounds: dict | None) -> str:
    """The on-policy rounds' first choices in words (``metrics/dgqnn.json: onpolicy_rounds``, column
    lists): for each round the success of the first choice of the model before it on the round's fresh
    training objects, with n and its Wilson interval, and whether the last round's interval lies above,
    below or across the first round's. Empty without rounds."""
    if not rounds or not rounds.get("round") or "first_choice_n" not in rounds:
        return ""
    parts, cis = [], []
    for r, k, n in zip(rounds["round"], rounds["first_choice_successes"], rounds["first_choice_n"]):
        ci = wilson_interval(int(k), int(n)) if n else None
        cis.append(ci)
        rate = f"{100 * k / n:.1f} %" if n else "not measured"
        parts.append(f"round {int(r)} {rate} {_interval_text(ci)} (n = {int(n)})")
    text = "first choice of the model before each round, on the round's fresh objects: " + ", ".join(parts)
    if len(cis) < 2 or cis[0] is None or cis[-1] is None:
        return text
    first, last = cis[0], cis[-1]
    trend = ("above the first round's interval" if last[0] > first[1] else
             "below the first round's interval" if last[1] < first[0] else
             "overlapping the first round's interval: the rounds do not separate at this n")
    return text + f"; the last round's interval lies {trend}"


__all__ = ["first_choice_sentence", "round_config", "generate_round", "policy_rows", "run_rounds", "Rounds",
           "ID_OFFSET", "EXPLORE_POLICIES", "ELITE_DRAWS"]
