"""Where the project's files live (all relative to the repository root)."""
from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # dyngrasp/ (this file is dyngrasp/infra/paths.py)
REPO_ROOT = PACKAGE_DIR.parent
ASSETS_DIR = REPO_ROOT / "assets"
HAND_DIR = ASSETS_DIR / "hand"
HAND_XML = HAND_DIR / "hand.xml"
HAND_SCENE_XML = ASSETS_DIR / "hand" / "scene.xml"
YCB_DIR = ASSETS_DIR / "ycb"
CACHE_DIR = REPO_ROOT / ".cache"
