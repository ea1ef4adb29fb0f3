"""``python -m patterngen.reproduce.robust DIR``: the showcase's robust.png and summary.json."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .data import run, summary
from .figures import robust_figure


def main(out: str = "robust-out") -> list[Path]:
    """Run the showcase in full and write its figure and numbers into ``out``."""
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    demo = run()
    fig = path / "robust.png"
    robust_figure(demo).savefig(fig, dpi=120)
    numbers = path / "summary.json"
    numbers.write_text(json.dumps(summary(demo), indent=1, allow_nan=True) + "\n")
    return [fig, numbers]


if __name__ == "__main__":  # pragma: no cover
    for written in main(*sys.argv[1:2]):
        print(written)
