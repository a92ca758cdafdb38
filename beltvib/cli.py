"""Command line: ``python -m beltvib response ...``, ``python -m beltvib multimode ...`` and ``python -m beltvib run ...``.

Bad input gives a one-line ``error: ...`` on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import sys

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2 (argparse's convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _literal(text: str):
    """A papermill parameter value: YAML literal (number, bool, string, list)."""
    import yaml

    return yaml.safe_load(text)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="beltvib", description="Non-linear forced vibration of viscoelastic moving belts "
                     "(multiple scales, J. Sound Vib. 1998, Part II).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("response", help="steady-state amplitude/phase/stability over a range of speeds",
                       description="Steady-state response of mode k (cubic (44), derived phase, slow-flow "
                       "stability) at n speeds evenly spaced in [GAMMA_MIN, GAMMA_MAX]. Writes CSV "
                       "(columns gamma, alpha_1..3, theta_1..3, stable_1..3; NaN where fewer roots).")
    r.add_argument("--Ee", type=float, required=True, help="elastic non-linearity E_e = E_0 A / T (eq. 13), >= 0")
    r.add_argument("--Ev", type=float, default=0.0, help="viscous parameter E_v (eq. 14), >= 0 (default 0)")
    r.add_argument("--e1", type=float, default=0.00083, help="pulley eccentricity / span length, >= 0 (default 0.00083)")
    r.add_argument("--r1", type=float, default=0.0733, help="pulley radius / span length, > 0; Omega = gamma / r1 "
                   "(default 0.0733)")
    r.add_argument("--gamma", nargs=3, metavar=("GAMMA_MIN", "GAMMA_MAX", "N"), default=["0.1", "0.4", "301"],
                   help="speed range and number of points, 0 <= gamma < 1 (default 0.1 0.4 301)")
    r.add_argument("--k", type=int, default=1, help="resonant mode number, a positive integer (default 1)")
    r.add_argument("--model", choices=["full", "quasi-static"], default="full",
                   help="full Kelvin non-linearity (eq. 27) or quasi-static stretch (eq. 57) (default full)")
    r.add_argument("--viscous", choices=["derived", "paper"], default="derived",
                   help="quasi-static only: viscous projection, ours or the paper's reuse of (57) (default derived)")
    r.add_argument("--forcing", choices=["derived", "printed"], default="derived",
                   help="forcing amplitude: derived from the boundary motion (2) or eq. (5) as printed "
                   "(twice as large) (default derived)")
    r.add_argument("--csv", default="-", metavar="FILE", help="write the CSV to FILE, '-' for stdout (default)")
    r.add_argument("--plot", metavar="FILE.png", help="also save a plot of the response curve")

    mm = sub.add_parser("multimode", help="multi-mode multiple scales over the resonant modes k, 3k, ..., (2M+1)k",
                        description="Steady states of the consistent first-order theory of the string (issue #9, "
                        "beltvib.multimode.continuation): every branch over [GAMMA_MIN, GAMMA_MAX], folds located, "
                        "stability from the slow flow. Writes CSV (columns branch, gamma, midspan_amplitude, stable, "
                        "is_fold, residual, abs_B<j>, re_B<j>, im_B<j>); the folds are in the first comment line.")
    mm.add_argument("--Ee", type=float, required=True, help="elastic non-linearity E_e = E_0 A / T (eq. 13), >= 0")
    mm.add_argument("--Ev", type=float, default=0.0, help="viscous parameter E_v (eq. 14), >= 0 (default 0)")
    mm.add_argument("--e1", type=float, default=0.00083, help="pulley eccentricity / span length, >= 0 (default 0.00083)")
    mm.add_argument("--r1", type=float, default=0.0733, help="pulley radius / span length, > 0 (default 0.0733)")
    mm.add_argument("--forcing", choices=["derived", "printed"], default="derived",
                    help="forcing amplitude: derived from the boundary motion (2) or eq. (5) as printed (default derived)")
    mm.add_argument("--span", nargs=2, metavar=("GAMMA_MIN", "GAMMA_MAX"), default=["0.1", "0.4"],
                    help="speed span, 0 <= GAMMA_MIN < GAMMA_MAX < 1 (default 0.1 0.4)")
    mm.add_argument("--n-gamma", type=int, default=301, help="resolution: largest step in gamma is span / (n - 1), "
                    "an integer >= 2 (default 301)")
    mm.add_argument("--k", type=int, default=1, help="resonant mode number, a positive integer (default 1)")
    mm.add_argument("--M", type=int, default=1, help="truncation: modes k, 3k, ..., (2M+1)k, an integer M >= 0 with "
                    "(2M+1)k <= 31; M = 0 is the single-mode theory (default 1)")
    mm.add_argument("--model", choices=["full", "quasi-static"], default="full",
                    help="full Kelvin non-linearity or quasi-static stretch (default full)")
    mm.add_argument("--viscous", choices=["derived", "paper"], default="derived",
                    help="quasi-static only: viscous projection (default derived)")
    mm.add_argument("--csv", default="-", metavar="FILE", help="write the CSV to FILE, '-' for stdout (default)")

    run = sub.add_parser("run", help="execute notebook runs of runs.yml with papermill",
                         description="Execute one run of runs.yml by name, or a template under notebooks/ by its "
                         "stem, with parameters overridden by -p NAME VALUE; or every run with --all.")
    run.add_argument("target", nargs="?", help="run name (runs.yml) or template stem (notebooks/<stem>.ipynb)")
    run.add_argument("-p", "--parameter", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                     help="override a parameter (VALUE is a YAML literal); repeatable")
    run.add_argument("--all", action="store_true", help="execute every run of runs.yml")
    run.add_argument("--output", default=None, help="output folder (default book/generated)")
    run.add_argument("--list", action="store_true", help="list the runs of runs.yml and exit")
    return parser


def _cmd_response(args) -> int:
    import numpy as np

    from .parameters import BeltParameters, check_mode_number
    from .response import response

    try:
        gmin, gmax = float(args.gamma[0]), float(args.gamma[1])
    except ValueError:
        raise ValueError(f"gamma = {args.gamma[:2]!r} is not allowed; allowed: two real numbers 0 <= gamma < 1") from None
    try:
        n = int(args.gamma[2])
    except ValueError:
        raise ValueError(f"N = {args.gamma[2]!r} is not allowed; allowed: an integer >= 1") from None
    if n < 1:
        raise ValueError(f"N = {n} is not allowed; allowed: an integer >= 1")
    check_mode_number(args.k)
    params = BeltParameters(Ee=args.Ee, Ev=args.Ev, e1=args.e1, r1=args.r1, forcing_convention=args.forcing)
    curve = response(params, np.linspace(gmin, gmax, n), k=args.k, model=args.model, viscous=args.viscous)
    if args.csv == "-":
        curve.to_csv(sys.stdout)
    else:
        curve.to_csv(args.csv)
    if args.plot:
        from .plotting import plot_response

        fig = plot_response(curve)
        fig.savefig(args.plot, dpi=150, metadata={"Software": None})
        print(f"plot written to {args.plot}", file=sys.stderr)
    return 0


def _cmd_multimode(args) -> int:
    from .multimode import continuation
    from .parameters import BeltParameters

    try:
        span = (float(args.span[0]), float(args.span[1]))
    except ValueError:
        raise ValueError(f"span = {args.span!r} is not allowed; allowed: two real numbers 0 <= GAMMA_MIN < GAMMA_MAX < 1") from None
    params = BeltParameters(Ee=args.Ee, Ev=args.Ev, e1=args.e1, r1=args.r1, forcing_convention=args.forcing)
    curve = continuation(params, span, k=args.k, M=args.M, model=args.model, viscous=args.viscous,
                         n_gamma=args.n_gamma)
    curve.to_csv(sys.stdout if args.csv == "-" else args.csv)
    if not curve.converged:
        print(f"beltvib: warning: multimode continuation incomplete: {'; '.join(curve.messages)}", file=sys.stderr)
    return 0


def _cmd_run(args) -> int:
    from .runs import DEFAULT_OUTPUT, execute, find_run, load_manifest

    if args.list:
        for r in load_manifest():
            print(f"{r.name:32s} {r.template.name:36s} {r.parameters}")
        return 0
    overrides = {name: _literal(value) for name, value in args.parameter}
    if args.all:
        if args.target or overrides:
            raise ValueError("--all = True is not allowed with a target or -p; allowed: --all alone")
        runs = load_manifest()
    elif args.target:
        runs = [find_run(args.target, overrides)]
    else:
        raise ValueError("target = None is not allowed; allowed: a run name, a template stem, or --all")
    done = execute(runs, output=args.output or DEFAULT_OUTPUT)
    print(f"{len(done)} notebook run(s) done", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "response":
            return _cmd_response(args)
        if args.command == "multimode":
            return _cmd_multimode(args)
        return _cmd_run(args)
    except ValueError as exc:
        print(f"beltvib: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        from .runs import RunFailed

        if isinstance(exc, RunFailed):
            print(f"beltvib: error: {exc}", file=sys.stderr)
            return 1
        raise
