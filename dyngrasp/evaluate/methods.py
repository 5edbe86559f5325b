"""The evaluation's vocabulary: its methods and its test sets (what params ``evaluate`` may name)."""

METHODS = ("paper", "ours", "ours_cem", "ours_round0", "random", "centroid", "static")  # evaluation methods
SETS = ("unseen", "ycb", "thin")  # evaluation sets
