"""The evaluation's vocabulary: its methods and its test sets (what params ``evaluate`` may name).

``ours`` is this artifact's planner: the GSNN's gesture, the DGQNN ensemble's scores of the
1000 sampled candidates, then the cross-entropy refinement of the best ones (GQ-CNN's CEM,
``evaluate.cem_iterations`` rounds), chosen over the plain argmax on the development set
(``evaluation.planner_selection``). ``ours_argmax`` is the same networks without the refinement:
the paper's sample-filter-argmax. ``ours_best_gesture`` goes beyond the paper in the choice of the
gesture: ``ours``'s action selection for each of the three gestures, and the gesture whose best
action the DGQNN scores highest instead of the GSNN's (``Planner.plan_best_gesture``).
"""

METHODS = ("paper", "ours", "ours_argmax", "ours_round0", "ours_best_gesture", "random", "centroid",
           "static")  # evaluation methods
SETS = ("unseen", "ycb", "thin")  # evaluation sets

# The learned planners among METHODS: each plans with a GSNN and a DGQNN (``evaluation.Planners``).
PLANNER_METHODS = ("paper", "ours", "ours_argmax", "ours_round0")

# The methods whose plan draws random numbers (candidates, a random action, the static planner's
# samples): a new candidate draw (``EvalConfig.draw``) changes their plans; ``centroid`` draws none.
DRAWN_METHODS = tuple(m for m in METHODS if m != "centroid")

# Each method's own random stream for planning a trial: a number fixed once per method, never reused
# for another, so that adding, removing or reordering methods draws no other method's candidates
# anew. A new method takes the next unused number (one above the largest here). The refined planner (``ours``) has drawn
# from stream 2 and the plain argmax (``ours_argmax``) from stream 1 since both were first evaluated.
PLAN_STREAM_IDS = {"paper": 0, "ours_argmax": 1, "ours": 2, "ours_round0": 3, "random": 4, "centroid": 5,
                   "static": 6, "ours_best_gesture": 7}


def plan_stream_id(method: str) -> int:
    """The number of ``method``'s planning stream (``infra.rng.stream(..., PLAN, id)``; a later
    candidate draw ``d`` adds ``d`` to that key: ``stream(..., PLAN, id, d)``)."""
    try:
        return PLAN_STREAM_IDS[method]
    except KeyError:
        raise ValueError(f"unknown evaluation method {method!r}; expected one of {', '.join(METHODS)}") from None
