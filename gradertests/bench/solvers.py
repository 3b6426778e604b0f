"""Solver reliability of assignment 01: the model answers on many generated LPs and QPs.

    python -m gradertests.bench.solvers [--problems 10000] [--seed 0] [--compare-every 10]

Runs the solution notebook's ``solve_lp``, ``solve_qp`` and ``min_norm_solution``
on ``--problems`` seeded problems of every kind the kit generates: the cases of the
hidden checks (random LPs with and without equalities, a face of optima, an
equality-only LP, infeasible and unbounded LPs; strictly convex, unconstrained,
singular, infeasible and unbounded QPs; consistent, rank-deficient and inconsistent
linear systems) and two kinds that trip cvxpy's default solver (inconsistent
equalities, unbounded equality-only LPs). Each outcome is judged by the hidden
checks' own judges against the answer known by construction; the run prints the
failures per kind (the kit promises 0) and the time per problem.

In the same run it times :func:`graspkit.optimize.solve_problem`, on every
``--compare-every``-th LP or QP, against a bare ``problem.solve()`` with the
solver it picks (the cost of the checks and certificates) and with cvxpy's
default solver (the cost of the whole choice), and counts how often the bare
solve gets it wrong: a status that disagrees with the construction, or an optimal
point that fails the hidden check's judge. It ends with::

    solver bench: 0 failures in 10000 problems (... s); solve_problem / bare solve ...

A benchmark, not a test (``make test`` does not run it): nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from gradertests.convex_optimization import (
    MIN_NORM_SOLUTION,
    SOLVE_LP,
    SOLVE_QP,
    _lp_case,
    lp_cases,
    min_norm_cases,
    qp_cases,
)
from gradertests.course.layout import REPO_ROOT
from gradertests.harness import Case, Outcome, evaluate
from graspkit.checks import quiet
from graspkit.optimize import SolveError, solve_problem, solvers_for
from graspkit.problems import as_rng

__all__ = ["extra_lp_cases", "main"]

ASSIGNMENT = "01_convex_optimization"
CHECKS = {"solve_lp": SOLVE_LP, "solve_qp": SOLVE_QP}
ALL_CHECKS = {**CHECKS, "min_norm_solution": MIN_NORM_SOLUTION}


def extra_lp_cases(seed: int) -> list[Case]:
    """Two kinds beyond the hidden checks', known by construction.

    ``D x = e`` with two copies of one row and different right-hand sides is
    infeasible (``y = (1, -1)`` has ``D^T y = 0``, ``e^T y != 0``); a cost with a
    part in the null space of ``D`` makes an equality-only LP unbounded along it.
    """
    rng = as_rng(seed)
    row = rng.normal(size=3)
    D_twice = np.vstack([row, row])
    e_twice = np.array([0.0, 1.0]) * rng.uniform(0.5, 2.0)
    D = rng.normal(size=(2, 4))
    null_direction = np.linalg.svd(D)[2][-1]
    c = D.T @ rng.normal(size=2) + rng.uniform(0.5, 2.0) * null_direction
    return [
        _lp_case("inconsistent equalities", "infeasible", np.inf, rng.normal(size=3), None, None,
                 D_twice, e_twice),
        _lp_case("an unbounded equality-only LP", "unbounded", -np.inf, c, None, None, D,
                 D @ rng.normal(size=4)),
    ]  # fmt: skip


def _cvxpy_problem(function: str, case: Case) -> cp.Problem:
    """The LP or QP of a case as a fresh cvxpy problem."""
    data = case.data
    x = cp.Variable(data["n"])
    if function == "solve_lp":
        objective = data["c"] @ x
    else:
        Q = (data["Q"] + data["Q"].T) / 2
        objective = cp.quad_form(x, cp.psd_wrap(Q)) + data["q"] @ x
    constraints = [] if data["A"] is None else [data["A"] @ x <= data["b"]]
    constraints += [] if data["D"] is None else [data["D"] @ x == data["e"]]
    return cp.Problem(cp.Minimize(objective), constraints)


def _timed(solve) -> tuple[float, str]:
    start = time.perf_counter()
    try:
        solve()
        status = "optimal"
    except SolveError as error:
        status = error.status
    except cp.error.SolverError:
        status = "solver_error"
    return time.perf_counter() - start, status


def _compare(function: str, case: Case, totals: dict, bare_wrong: Counter) -> None:
    """Time solve_problem and a bare solve of the same problem; note where the bare one is wrong.

    The bare solve is wrong when its status differs from the construction's, or when
    its point fails the hidden check's judge (feasibility, objective value).
    """
    path = "optimal" if case.data["status"] == "optimal" else "no optimum"
    checked = _cvxpy_problem(function, case)
    seconds, _ = _timed(lambda: solve_problem(checked))
    totals["solve_problem", path] += seconds
    totals["compared", path] += 1
    same = _cvxpy_problem(function, case)
    seconds, _ = _timed(lambda: same.solve(solver=solvers_for(same)[0]))
    totals["same solver", path] += seconds
    bare = _cvxpy_problem(function, case)
    seconds, _ = _timed(bare.solve)
    totals["bare", path] += seconds
    if bare.status != case.data["status"]:
        bare_wrong[f"{case.kind}: status {bare.status or 'raised SolverError'}"] += 1
    elif bare.status == "optimal":
        point = Outcome(value=np.array(bare.variables()[0].value))
        if CHECKS[function].judge_case(case, point) is not None:
            bare_wrong[f"{case.kind}: point fails the judge ({bare.solver_stats.solver_name})"] += 1


def _answers() -> dict:
    from gradertests.course.submissions import answer_namespace

    return answer_namespace(REPO_ROOT / "solutions" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb")


#: The cases each graded function is run on, by function.
BUILDERS = {
    "solve_lp": lambda seed: lp_cases(seed) + extra_lp_cases(seed),
    "solve_qp": qp_cases,
    "min_norm_solution": min_norm_cases,
}


@dataclass
class _Tally:
    """What a run counted: problems and failures per kind, compared solves and their times."""

    compare_every: int
    counts: Counter = field(default_factory=Counter)
    failures: Counter = field(default_factory=Counter)
    reasons: defaultdict = field(default_factory=lambda: defaultdict(Counter))
    totals: Counter = field(default_factory=Counter)
    bare_wrong: Counter = field(default_factory=Counter)

    def record(self, function: str, case: Case, outcome: Outcome) -> None:
        """Judge one outcome; on every ``compare_every``-th LP or QP, time the solves too."""
        self.counts[case.kind] += 1
        problem = ALL_CHECKS[function].judge_case(case, outcome)
        if problem is not None:
            self.failures[case.kind] += 1
            self.reasons[case.kind][problem] += 1
        if function in CHECKS and sum(self.counts.values()) % self.compare_every == 0:
            _compare(function, case, self.totals, self.bare_wrong)

    def total(self, name: str) -> float:
        """The time of ``name`` over both paths (optimal and no optimum)."""
        return sum(v for (key, _), v in self.totals.items() if key == name)


def _run_cases(namespace: dict, function: str, cases: list[Case], tally: _Tally) -> None:
    with quiet():
        outcomes = evaluate(namespace[function], cases, ALL_CHECKS[function].spies)
        for case, outcome in zip(cases, outcomes, strict=True):
            tally.record(function, case, outcome)


def _progress(solved: int, batch: int, tally: _Tally, start: float) -> None:
    """Every 500 problems, a line on stderr."""
    if solved // 500 > (solved - batch) // 500:
        print(
            f"{solved} problems, {sum(tally.failures.values())} failures, "
            f"{time.perf_counter() - start:.0f} s",
            file=sys.stderr,
            flush=True,
        )


def _print_report(tally: _Tally, solved: int, elapsed: float, seeds: tuple[int, int]) -> None:
    print(f"{'kind':<72} {'problems':>8} {'failures':>8}")
    for kind, count in tally.counts.items():
        print(f"{kind:<72} {count:>8} {tally.failures[kind]:>8}")
        for reason, times in tally.reasons[kind].most_common(3):
            print(f"    {times} x {reason}")
    totals = tally.totals
    compared = int(totals["compared", "optimal"] + totals["compared", "no optimum"])
    print(f"bare problem.solve() (cvxpy's default) wrong, of {compared} LPs/QPs compared:")
    for what, times in tally.bare_wrong.most_common() or [("none", 0)]:
        print(f"    {times} x {what}")
    print("time of solve_problem / time of a bare problem.solve() on the same problems:")
    for baseline in ("same solver", "bare"):
        for path in ("optimal", "no optimum"):
            mine, other = totals["solve_problem", path], totals[baseline, path]
            print(
                f"    {baseline:<11} {path:<10}: {mine / other:.2f}x ({mine:.1f} s / {other:.1f} s)"
            )
    print(
        f"solver bench: {sum(tally.failures.values())} failures in {solved} problems "
        f"({elapsed:.1f} s, seeds {seeds[0]}..{seeds[1]}); solve_problem / bare solve with "
        f"the same solver: {tally.total('solve_problem') / tally.total('same solver'):.2f}x, "
        f"/ cvxpy's default: {tally.total('solve_problem') / tally.total('bare'):.2f}x"
    )


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=10_000, help="problems to solve")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument(
        "--compare-every", type=int, default=10, help="time solve_problem on every k-th LP/QP"
    )
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the bench and print failures per kind, times and the overhead ratio."""
    args = _arguments(argv)
    namespace = _answers()
    tally = _Tally(args.compare_every)
    solved, seed, start = 0, args.seed, time.perf_counter()
    while solved < args.problems:
        for function, build in BUILDERS.items():
            with quiet():
                cases = build(seed)[: args.problems - solved]
            _run_cases(namespace, function, cases, tally)
            solved += len(cases)
            _progress(solved, len(cases), tally, start)
            if solved >= args.problems:
                break
        seed += 1
    _print_report(tally, solved, time.perf_counter() - start, (args.seed, seed - 1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
