"""Where the tests find the repository and the shared real samples (../shared beside the checkout)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REAL = SHARED / "data" / "real"  # real RGB-D samples, bags and face photos (absent in a lone clone: those tests skip)
