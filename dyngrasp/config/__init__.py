"""The top of the library: ``params.yaml`` loaded and validated (:mod:`dyngrasp.config.params`) and the
parameter profiles (:mod:`dyngrasp.config.profiles`). Each layer builds its own configuration from the
validated params (``SceneConfig.from_params``, ``GenConfig.from_params``, ``EvalConfig.from_params`` ...)."""
from dyngrasp.config.params import load_params, validate

__all__ = ["load_params", "validate"]
