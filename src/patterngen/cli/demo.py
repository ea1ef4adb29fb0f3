"""``patterngen demo``: the built-in showcases and the files they write.

Part of the command line (with :mod:`patterngen.cli`, the only modules that read files or
print). ``demo cart-pendulum`` reproduces Section V
(:mod:`patterngen.reproduce.cart_pendulum`), ``demo formation`` runs
:mod:`patterngen.reproduce.formation`, ``demo double-integrator`` prints a design summary.
Every file is computed first and then written atomically (:mod:`patterngen.cli.output`);
nothing else in the output directory is touched.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from ..design import design
from ..problem.pattern import TargetPattern
from .output import UsageError, png_bytes, prepare_out, write_files

__all__ = ["FORMATION_FILES", "RING_FILES", "add_parser", "cmd_demo", "demo_formation",
           "demo_ring"]  # fmt: skip


def add_parser(sub) -> None:
    """The ``demo`` subcommand."""
    m = sub.add_parser("demo", help="run a built-in example")
    m.add_argument(
        "name",
        nargs="?",
        default="cart-pendulum",
        choices=("cart-pendulum", "double-integrator", "formation"),
        help="cart-pendulum (default): reproduce Figs. 3-7 of Section V into --out; "
        "double-integrator: print a design summary; formation: N heterogeneous agents in "
        "a travelling wave (trajectories, re-phasing, baselines, robustness, ω sweep, "
        "scaling table, summary.json, spec.json), under two minutes",
    )
    m.add_argument(
        "--out",
        default=_DefaultOut("demo-out"),
        metavar="DIR",
        help="output directory (default: demo-out; demo-formation for formation)",
    )
    m.add_argument("--agents", type=int, metavar="N", help="formation: agents (default 6)")
    m.add_argument(
        "--workers",
        type=int,
        metavar="K",
        help="formation: Dask workers for robustness and sweep (default 2; 0: serial)",
    )
    m.add_argument(
        "--scaling-max",
        type=int,
        metavar="N",
        help="formation: largest N of the design-time table (default 400; sizes that "
        "would not fit the two-minute budget are skipped and listed)",
    )
    m.add_argument(
        "--ring",
        type=int,
        metavar="N",
        help="formation: instead, N identical agents on a ring designed exactly through the "
        "block DFT (any N: 10000 in seconds): writes ring_wave.png, ring_rephasing.png, "
        "ring_locality.png, ring_scaling.png and ring_summary.json",
    )
    m.set_defaults(func=cmd_demo)


class _DefaultOut(str):
    """The --out default: ``demo-out``, except ``demo-formation`` for ``demo formation``."""


def cmd_demo(args) -> int:
    """``patterngen demo``: dispatch to the three demos."""
    formation_only = {"--agents": args.agents, "--scaling-max": args.scaling_max,
                      "--ring": args.ring}  # fmt: skip
    if args.name != "formation":
        given = [k for k, v in formation_only.items() if v is not None]
        if args.workers is not None:
            given.append("--workers")
        if given:
            raise UsageError(f"{', '.join(given)} apply to 'demo formation' only")
    if args.name == "formation":
        out = "demo-formation" if isinstance(args.out, _DefaultOut) else args.out
        if args.ring is not None:
            given = [k for k, v in formation_only.items() if v is not None and k != "--ring"]
            return demo_ring(Path(out), args.ring, given=given)
        return demo_formation(
            Path(out),
            agents=6 if args.agents is None else args.agents,
            workers=2 if args.workers is None else args.workers,
            scaling_max=400 if args.scaling_max is None else args.scaling_max,
        )
    if args.name == "cart-pendulum":
        return _demo_cart_pendulum(Path(args.out))
    return _demo_double_integrator()


#: The PNG resolution of the demo figures [dots per inch].
DEMO_DPI = 110
#: GIF playback rate: the animation has 5 frames per simulated second, played at 2x.
GIF_FPS = 10


def _demo_cart_pendulum(out: Path) -> int:
    """Section V of the paper: Figs. 3–7, an animated GIF and summary.json in ``out``.

    Everything is computed and drawn first; the seven files are then written, each
    atomically (:mod:`patterngen.cli.output`); nothing else in ``out`` is touched.
    """
    import tempfile
    import time

    start = time.perf_counter()
    prepare_out(out)
    steps = 6

    def step(k: int, message: str) -> None:
        print(
            f"[{k}/{steps} {time.perf_counter() - start:5.1f} s] {message}",
            file=sys.stderr,
            flush=True,
        )

    step(1, "Fig. 3: designing and simulating the six patterns of Table I")
    from ..reproduce import cart_pendulum as rc

    f3 = rc.fig3()
    step(2, "Figs. 4/5: replanning, optimal (Y, V) vs the (Y, V) = (0, 0) regulator, ħ_x = 100, 3")
    rp = rc.replanning()
    step(3, "Figs. 6/7: nonlinear plant (50), linear (48) vs the Hopf generator (54)")
    na = rc.nonlinear_augmentation()
    step(4, "drawing fig3 … fig7")
    from ..reproduce.cart_pendulum import figures
    from ..reproduce.cart_pendulum.animation import fig6_7_animation

    files = {
        f"{name}.png": png_bytes(make(data), dpi=DEMO_DPI)
        for name, make, data in (
            ("fig3", figures.fig3, f3),
            ("fig4", figures.fig4, rp),
            ("fig5", figures.fig5, rp),
            ("fig6", figures.fig6, na),
            ("fig7", figures.fig7, na),
        )
    }
    frames = fig6_7_animation(na)
    step(5, f"drawing fig6_7.gif ({frames.frame_count} frames)")
    from matplotlib.animation import PillowWriter

    writer = PillowWriter(fps=GIF_FPS)
    with tempfile.TemporaryDirectory() as tmp:  # Pillow writes to a path: a private one
        gif = Path(tmp) / "fig6_7.gif"
        with writer.saving(frames.fig, str(gif), dpi=frames.fig.dpi):
            for k in range(frames.frame_count):
                frames.update(k)
                writer.grab_frame()
        files["fig6_7.gif"] = gif.read_bytes()
    step(6, "writing the files")
    summary = rc.summary(f3, rp, na)
    summary["elapsed_seconds"] = round(time.perf_counter() - start, 2)
    files["summary.json"] = (json.dumps(summary, indent=2) + "\n").encode("utf-8")
    written = write_files(out, files)
    _print_demo_summary(summary, written)
    return 0


def _print_demo_summary(s: dict, written: list[Path]) -> None:
    costs = ", ".join(f"({k}) {v / 1e6:.2f}" for k, v in s["costs"].items())
    rep, nl = s["replanning"], s["nonlinear"]
    fall = f"falls at t = {nl['linear_fall_time']:.2f} s" if nl["linear_fell"] else "does not fall"
    print("Cart–pendulum of Section V (Ludeke & Iwasaki, IEEE TAC):")
    print(f"  Fig. 3 optimal costs [10^6]: {costs}")
    print(
        f"  Figs. 4/5 offset o_c after the 1st / 2nd impulse: optimal "
        f"{rep['optimal']['first']:.3f} / {rep['optimal']['second']:.3f} m, regulator "
        f"{rep['regulator']['first']:.3f} / {rep['regulator']['second']:.3f} m"
    )
    print(
        f"  Figs. 6/7 a_o = {s['a_o']:.4f}; linear controller {fall}; Hopf generator θ "
        f"amplitude over the last {nl['hopf_amplitude_window']:g} s = "
        f"{nl['hopf_theta_amplitude']:.4f} rad"
    )
    print(f"  wrote {len(written)} files in {s['elapsed_seconds']:.1f} s:")
    for p in written:
        print(f"    {p}")


def _demo_double_integrator() -> int:
    from ..examples import double_integrator

    plant, pattern, X, U = double_integrator()
    print("Built-in example: the sliding block of Section II-B (ÿ = u + w₁, y = position + w₂),")
    print("pattern: come to rest at any position (Λ = 0). Theorem 2 design, fully verified:\n")
    res = design(plant, pattern, X=X, U=U, verify="full")
    print(res.summary())
    h2 = design(plant, TargetPattern(pattern.Lam), X=np.zeros_like(X), U=np.zeros_like(U))
    print(f"\nFor comparison, the standard H2 (LQG) cost, (X, U) = (0, 0): {h2.cost:.10g}")
    return 0


#: The files ``demo formation`` writes (and the only ones it touches in DIR).
FORMATION_FILES = (
    "trajectories.png",
    "rephasing.png",
    "costs.png",
    "sweep.png",
    "robustness.png",
    "scaling.png",
    "sweep.csv",
    "summary.json",
    "spec.json",
)


def demo_formation(out: Path, *, agents: int, workers: int | None, scaling_max: int) -> int:
    """``patterngen demo formation``: the showcase of :mod:`patterngen.reproduce.formation`."""
    start = time.perf_counter()
    if agents < 2:
        raise ValueError(f"--agents should be ≥ 2, got {agents}")
    prepare_out(out)

    def say(message: str) -> None:
        print(f"[{time.perf_counter() - start:5.1f} s] {message}", file=sys.stderr, flush=True)

    from ..parallel import dask_available
    from ..reproduce import formation as rf
    from ..reproduce.formation.figures import figures

    if not dask_available() and workers != 0:
        say("note: dask.distributed is not installed: robustness and sweep run serially")
        workers = 0
    demo = rf.run(agents, workers=workers, scaling_max=scaling_max, log=say)
    say("drawing the figures")
    files = {name: png_bytes(fig) for name, fig in figures(demo).items()}
    summary = rf.summary(demo)
    summary["elapsed_seconds"] = round(time.perf_counter() - start, 2)
    files["sweep.csv"] = demo.sweep.to_csv().encode()
    files["summary.json"] = (json.dumps(summary, indent=2) + "\n").encode()
    files["spec.json"] = (json.dumps(rf.spec_mapping(demo)) + "\n").encode()
    assert set(files) == set(FORMATION_FILES)
    written = write_files(out, files)
    s = summary
    print(f"Heterogeneous formation, {s['agents']} agents (n = {s['n']}), ω = {s['omega']:g}:")
    print(
        f"  cost: optimal {s['cost_optimal']:.6g}, separation {s['cost_separation']:.6g}, "
        f"regulator {s['cost_regulator']:.6g}"
    )
    print(f"  after the kick every neighbour lags by 360/N ± {s['phase_error_deg']:.2g} deg")
    print(f"  robustness: {demo.robustness.headline()}")
    sc = ", ".join(f"N={k}: {v:.2f} s" for k, v in s["scaling"].items())
    print(
        f"  design time: {sc}"
        + (f" (skipped {list(s['scaling_skipped'])})" if s["scaling_skipped"] else "")
    )
    print(f"  wrote {len(written)} files in {s['elapsed_seconds']:.1f} s:")
    for p in written:
        print(f"    {p}")
    return 0


#: The files ``demo formation --ring N`` writes (and the only ones it touches in DIR).
RING_FILES = (
    "ring_wave.png",
    "ring_rephasing.png",
    "ring_locality.png",
    "ring_scaling.png",
    "ring_summary.json",
)


def demo_ring(out: Path, agents: int, *, given=()) -> int:
    """``patterngen demo formation --ring N``: :mod:`patterngen.reproduce.ring`."""
    start = time.perf_counter()
    if given:
        raise UsageError(f"{', '.join(given)} do not apply to 'demo formation --ring N'")
    if agents < 3:
        raise UsageError(f"--ring should be ≥ 3 agents, got {agents}")
    prepare_out(out)

    def say(message: str) -> None:
        print(f"[{time.perf_counter() - start:5.1f} s] {message}", file=sys.stderr, flush=True)

    from ..reproduce.ring import data as showcase
    from ..reproduce.ring.figures import figures

    demo = showcase.run(agents, log=say)
    say("drawing the figures")
    files = {name: png_bytes(fig) for name, fig in figures(demo).items()}
    s = showcase.summary(demo)
    s["elapsed_seconds"] = round(time.perf_counter() - start, 2)
    files["ring_summary.json"] = (json.dumps(s, indent=2) + "\n").encode()
    assert set(files) == set(RING_FILES)
    written = write_files(out, files)
    print(f"Ring of {agents} identical agents (n = {s['n']}), travelling wave k = 1, ω = 1:")
    print(f"  cost {s['cost_optimal']:.10g} (accuracy {s['accuracy']:.1e}), designed in "
          f"{s['design_seconds']:.2f} s through the block DFT, verified")  # fmt: skip
    sim = f"simulated in {s['simulation_seconds']:.2f} s"
    print(f"  a push on agent {s['push']['agent']} re-phases the wave by "
          f"{s['phase_shift_deg']:.3g} deg ({sim})")  # fmt: skip
    rows = {r["neighbours"]: r for r in s["locality"]["rows"]}
    print(f"  controller truncated to ±1 / ±2 neighbours: cost × {rows[1]['ratio']:.6f} / "
          f"{rows[2]['ratio']:.6f} (N = {s['locality']['agents']}, exact)")  # fmt: skip
    print(f"  wrote {len(written)} files in {s['elapsed_seconds']:.1f} s:")
    for p in written:
        print(f"    {p}")
    return 0
