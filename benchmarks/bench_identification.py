"""Identification on the paper's arm, on the bench and on the UR5: the Monte Carlo of issue 27 §2.

Run:  python benchmarks/bench_identification.py [--seeds 100] [--cases paper-exp paper-bench ur5-sim]
          [--loop-duration S] [--no-loop]

For each case (:data:`nnsmc_pin.studies.identification_study.CASES`), the excitation is run in
closed loop by the scenario's SMC once per seed, logged, noised by the seed and identified by
weighted least squares, log-Cholesky and the pseudo-inertia LMI; the table gives the median and
p95 of the inertial base-parameter error, the share physically consistent and the held-out torque
errors. Then SMC, PD+G, ASMC, NNSMC and Slotine-Li run ``paper-exp`` and ``paper-bench`` with the
identified nominal (the log-Cholesky fit of the first seed), the true model and the +-30 % priors.
Every table of docs/paper/identification.md is printed here; the wall times and the machine's load
are printed with them.
"""

from __future__ import annotations

import argparse
import os
import time

# One BLAS thread: the fits' matrices are small (a few thousand rows), and on a loaded 2-core
# machine OpenBLAS's spinning threads made a weighted least squares take 4.5 s instead of 0.05 s.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from nnsmc_pin.studies import identification_study as study  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100, help="noise seeds per case (default 100)")
    parser.add_argument(
        "--cases",
        nargs="+",
        default=[case.scenario for case in study.CASES],
        choices=[case.scenario for case in study.CASES],
        help="the Monte Carlo cases",
    )
    parser.add_argument("--loop-duration", type=float, default=None, help="closed-loop runs' length [s]")
    parser.add_argument("--no-loop", action="store_true", help="skip the closed-loop comparison")
    args = parser.parse_args()
    cases = [case for case in study.CASES if case.scenario in args.cases]
    loop = () if args.no_loop else [name for name in study.LOOP_SCENARIOS if name in args.cases]
    print(
        f"load before: {' '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} cores",
        flush=True,
    )
    start = time.perf_counter()
    study.run_study(
        range(args.seeds), cases, loop, args.loop_duration, echo=lambda line: print(line, flush=True)
    )
    print(
        f"total {time.perf_counter() - start:.0f} s; load after: "
        f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}"
    )


if __name__ == "__main__":
    main()
