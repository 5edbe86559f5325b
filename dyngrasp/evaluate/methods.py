"""The evaluation's vocabulary: its methods and its test sets (what params ``evaluate`` may name).

``ours`` is this artifact's planner: the DGQNN ensemble's scores of the 1000 sampled candidates,
then the cross-entropy refinement of the best ones (GQ-CNN's CEM, ``evaluate.cem_iterations``
rounds), run for each gesture, and the gesture whose best action scores highest
(``evaluate.gesture_choice: outcome``; ``gsnn``: the GSNN's argmax). Each addition is judged on the
development set (``evaluation.planner_selection``) against ``ours`` without it: ``ours_argmax`` (no
refinement: the paper's sample-filter-argmax), ``ours_round0`` (the DGQNN before the on-policy rounds)
and ``ours_gsnn_gesture`` (the GSNN's gesture, as in the paper).
"""

METHODS = ("paper", "ours", "ours_argmax", "ours_round0", "ours_gsnn_gesture", "random", "centroid",
           "static")  # evaluation methods
SETS = ("unseen", "ycb", "thin")  # evaluation sets

# The learned planners among METHODS: each plans with a GSNN and a DGQNN (``evaluation.Planners``).
PLANNER_METHODS = ("paper", "ours", "ours_argmax", "ours_round0", "ours_gsnn_gesture")

# The methods whose plan draws random numbers (candidates, a random action, the static planner's
# samples): a new candidate draw (``EvalConfig.draw``) changes their plans; ``centroid`` draws none.
DRAWN_METHODS = tuple(m for m in METHODS if m != "centroid")

# Each planner's own random stream for planning a trial: a number fixed once per planner, never reused
# for another, so that adding, removing or reordering methods draws no other method's candidates
# anew. A new planner takes the next unused number (one above the largest here). A stream stays with
# its planner when the planner's name changes: the outcome-driven gesture choice was first evaluated
# beside ours (stream 7) and became ``ours`` when the development set chose it; the GSNN-gesture planner
# that had been ``ours`` (stream 2) is ``ours_gsnn_gesture``. The plain argmax (``ours_argmax``) has
# drawn from stream 1 since it was first evaluated.
PLAN_STREAM_IDS = {"paper": 0, "ours_argmax": 1, "ours_gsnn_gesture": 2, "ours_round0": 3, "random": 4,
                   "centroid": 5, "static": 6, "ours": 7}


def plan_stream_id(method: str) -> int:
    """The number of ``method``'s planning stream (``infra.rng.stream(..., PLAN, id)``; a later
    candidate draw ``d`` adds ``d`` to that key: ``stream(..., PLAN, id, d)``)."""
    try:
        return PLAN_STREAM_IDS[method]
    except KeyError:
        raise ValueError(f"unknown evaluation method {method!r}; expected one of {', '.join(METHODS)}") from None
