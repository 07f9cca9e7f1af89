"""The browser tests reuse the web tests' helpers (a populated instance with real videos)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "web"))
