"""``shoulder-pin study``: a population or sensitivity study on Dask (the ``studies`` extra)."""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

from shoulder_pin.errors import ShoulderPinError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study`` subcommand."""
    p = sub.add_parser(
        "study",
        help="population / sensitivity study on Dask (local cores or any scheduler)",
        description="Run SPEC (TOML; --example prints a commented one) in chunks on a local Dask"
        " cluster or on --scheduler; rerunning the same command resumes from the finished chunks.",
    )
    p.add_argument("spec", nargs="?", type=Path, help="the study spec (TOML)")
    p.add_argument("--out", type=Path, help="the study's folder (created; resumed if it exists)")
    p.add_argument("--samples", type=int, default=None, help="override the spec's sample count")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler: tcp://HOST:PORT or its --scheduler-file (.json);"
        " default: a local cluster on this machine's cores",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: the cores; 0: in this process, no Dask)",
    )
    p.add_argument("--no-figures", action="store_true", help="write the report without figures")
    p.add_argument("--example", action="store_true", help="print a commented example spec")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the study, with a progress bar; print where the outputs are and the headline spread."""
    from shoulder_pin import studies

    if args.example:
        print(studies.example_spec_text(), end="")
        return 0
    if args.spec is None or args.out is None:
        raise ShoulderPinError("study: give SPEC and --out DIR (or --example for a spec to start)")
    if args.scheduler is not None and args.workers is not None:
        raise ShoulderPinError("study: --workers is for the local cluster; not with --scheduler")
    studies.check_extra()
    spec = studies.load_spec(args.spec)
    if args.samples is not None:
        spec = spec.with_samples(args.samples)
    figures = not args.no_figures and importlib.util.find_spec("matplotlib") is not None
    bar = _Bar()
    try:
        res = studies.study(
            spec,
            args.scheduler,
            out=args.out,
            workers=args.workers,
            progress=bar,
            figures=figures,
        )
    except KeyboardInterrupt:
        bar.close()
        print(f"interrupted: the finished chunks are in {args.out}; the same command resumes")
        raise
    finally:
        bar.close()
    _print_summary(res)
    return 0


class _Bar:
    """A tqdm progress bar over the model runs (plain lines without tqdm)."""

    def __init__(self) -> None:
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            try:
                from tqdm import tqdm
            except ImportError:
                print(f"  {done} of {total} samples", flush=True)
                return
            self.bar = tqdm(total=total, initial=done, unit="sample", smoothing=0.1)
        else:
            self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _print_summary(res) -> None:
    s = res.summary
    print(f"wrote {res.out}/samples.parquet, curves.parquet, summary.json and report.md")
    if s["n_invalid"]:
        print(
            f"{s['n_invalid']} of {s['n_runs']} runs had invalid parameters (their error is kept)"
        )
    print("movement                  peak reaction [% BW] p5 / p50 / p95   runs with infeasible")
    for label, mov in s["movements"].items():
        st = s["outputs"][f"{label}/peak_R_bw_pct"]
        frac = mov["fraction_with_infeasible_frames"]
        spread = " / ".join(
            "-" if st.get(k) is None else f"{st[k]:.1f}" for k in ("p5", "p50", "p95")
        )
        share = "-" if frac is None else f"{100 * frac:.1f} %"
        print(f"{label:25s} {spread:>32s}   {share}")
    for name, ind in s.get("sobol", {}).items():
        if name.endswith("peak_R_bw_pct") and "note" not in ind:
            top = sorted(ind.items(), key=lambda kv: -kv[1]["ST"])[:3]
            text = ", ".join(f"{k} ST = {v['ST']:.2f}" for k, v in top)
            print(f"Sobol' {name}: {text}")
