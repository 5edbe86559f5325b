"""One dynamic grasp episode (pre-shape, guarded approach, close, lift 30 cm, push, measure), written
once as a schedule (:mod:`dyngrasp.sim.episode.schedule`) that two steppers run: MuJoCo on the CPU
(:mod:`dyngrasp.sim.episode.cpu`, bit-reproducible) and B worlds at once on MuJoCo Warp
(:mod:`dyngrasp.sim.episode.mjwarp`, float32, the ``gpu`` extra).

The public names of the CPU episode are re-exported here: ``from dyngrasp.sim import episode``
then ``episode.run_episode(...)``.
"""
from dyngrasp.sim.episode.schedule import (FAILURE_REASONS, Q_SUCCESS_THRESHOLD, SUCCESS_VARIANCE_CM2,
    quality_from_variance)
from dyngrasp.sim.episode.cpu import (REFERENCE_CONFIG, EpisodeConfig, EpisodeResult, Randomization,
    draw_push_forces, pregrasp_collides, preshape, randomized_fields, run_episode)
from dyngrasp.sim.hand import is_hand_body

__all__ = ["FAILURE_REASONS", "Q_SUCCESS_THRESHOLD", "REFERENCE_CONFIG", "SUCCESS_VARIANCE_CM2", "EpisodeConfig",
           "EpisodeResult", "Randomization", "draw_push_forces", "is_hand_body", "pregrasp_collides", "preshape",
           "quality_from_variance", "randomized_fields", "run_episode"]
