"""How often the model answers of 05_contact_forces fail, on many random problems.

The model answers are the solution notebook's own ``min_norm_contact_forces`` and
``is_force_closure`` (its setup cell and solution cells, run in a fresh namespace as
:func:`gradertests.course.submissions.answer_namespace` does), judged as the hidden checks
judge them, together with the reference computations the checks rely on. Two runs:

- **contact forces**: ``k`` soft fingers (3 or 4, alternately) at random points of the
  cube, random ``mu`` in [0.2, 1], ``gamma`` in [0, 0.3], ``n`` in {3, 4, 5, 6, 8, 12},
  and ``w = -G f0`` for a random ``f0`` in the pyramids, so that every problem is
  feasible by construction; nothing is filtered. A failure is a reference optimum that
  is not ``optimal`` or a model answer that the judge of the hidden check fails (it
  raises, its forces do not balance ``w``, leave a pyramid, or have a larger ``|f|^2``).
- **force closure**: 2 to 4 fingers at random points of the cube, random ``mu`` in
  [0, 1] and ``gamma`` in [0, 0.3] (one grasp in ten frictionless, one in ten without
  torsion), ``n`` as above. A failure is a model answer that raises, returns something
  else than a boolean, or contradicts a clear verdict of the reference
  (:func:`~gradertests.reference.contact_forces.clear_closure`); grasps without a clear
  verdict (near the boundary) count only if the model raises there.

``--compare-default`` also runs the contact-force model with cvxpy's default solver
(the solution's source with its ``solver=cp.CLARABEL`` removed) on the same problems.

Run ``python -m gradertests.bench.contact_solvers`` (10,000 problems of each kind by
default; ``--problems N`` for fewer). It prints one line per run and exits non-zero if
a model answer or the reference failed. Not part of ``make test``.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import nbformat
import numpy as np

from gradertests.contact_forces import CUBE, _force_case, judge_forces
from gradertests.course.layout import REPO_ROOT
from gradertests.course.submissions import answer_namespace, solution_answers
from gradertests.harness import Outcome, as_result, as_verdict
from gradertests.reference.contact_forces import clear_closure, grasp_map
from gradertests.reference.friction_cones import soft_finger_edges
from graspkit.checks import quiet
from graspkit.contacts import random_box_contact_frame

__all__ = ["Tally", "force_problem", "closure_problem", "bench_forces", "bench_closure", "main"]

SOLUTION = REPO_ROOT / "solutions" / "05_contact_forces" / "05_contact_forces.ipynb"
EDGE_COUNTS = (3, 4, 5, 6, 8, 12)


@dataclass
class Tally:
    """Counts of one run: problems, failures by reason, and other outcomes worth saying."""

    name: str
    problems: int = 0
    failures: Counter = field(default_factory=Counter)
    notes: Counter = field(default_factory=Counter)
    seconds: float = 0.0

    def line(self) -> str:
        """One line: problems, failures (by reason), notes and the time taken."""
        failed = sum(self.failures.values())
        reasons = "; ".join(f"{count} {why}" for why, count in self.failures.most_common())
        notes = ", ".join(f"{count} {what}" for what, count in sorted(self.notes.items()))
        return (
            f"{self.name}: {self.problems} problems, {failed} failures"
            + (f" ({reasons})" if reasons else "")
            + (f"; {notes}" if notes else "")
            + f"; {self.seconds:.0f} s"
        )


def _call(function: Callable, args: tuple) -> Outcome:
    with quiet(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return Outcome(value=as_result(function(*args)))
        except Exception as error:  # the model answer failing is what is counted
            return Outcome(error=type(error).__name__, message=str(error))


def force_problem(rng: np.random.Generator, k: int):
    """A random feasible contact-force problem ``(G, w, mu, gamma, n)`` with k fingers."""
    G = grasp_map([random_box_contact_frame(CUBE, rng) for _ in range(k)])
    mu, gamma = rng.uniform(0.2, 1.0), rng.uniform(0.0, 0.3)
    n = int(rng.choice(EDGE_COUNTS))
    edges = soft_finger_edges(mu, gamma, n)
    used = rng.random((edges.shape[1], k)) < 0.5  # some edges unused: forces on faces too
    weights = rng.exponential(size=(edges.shape[1], k)) * used
    f0 = np.concatenate([edges @ weights[:, i] for i in range(k)])
    return G, -G @ f0, mu, gamma, n


def closure_problem(rng: np.random.Generator):
    """A random grasp ``(G, mu, gamma, n)``: 2 to 4 fingers, some cones degenerate."""
    k = int(rng.integers(2, 5))
    G = grasp_map([random_box_contact_frame(CUBE, rng) for _ in range(k)])
    mu, gamma = rng.uniform(0.0, 1.0), rng.uniform(0.0, 0.3)
    kind = rng.random()
    if kind < 0.1:
        mu = 0.0
    elif kind < 0.2:
        gamma = 0.0
    return G, mu, gamma, int(rng.choice(EDGE_COUNTS))


def _progress(tally: Tally, every: int, start: float) -> None:
    if every and tally.problems % every == 0:
        tally.seconds = time.perf_counter() - start
        print(f"  so far: {tally.line()}", file=sys.stderr, flush=True)


def bench_forces(function: Callable, problems: int, seed: int, name: str, every: int = 0) -> Tally:
    """Judge ``function`` (a ``min_norm_contact_forces``) on random feasible problems."""
    rng = np.random.default_rng(seed)
    tally = Tally(name)
    start = time.perf_counter()
    for index in range(problems):
        G, w, mu, gamma, n = force_problem(rng, 3 + index % 2)
        tally.problems += 1
        try:
            case = _force_case("a random feasible problem", G, w, mu, gamma, n)
        except RuntimeError:
            tally.failures["the reference QP did not reach 'optimal'"] += 1
            continue
        if case.data["status"] != "optimal":
            tally.failures["the reference called a feasible problem infeasible"] += 1
            continue
        reason = judge_forces(case, _call(function, case.args))
        if reason is not None:
            tally.failures[reason] += 1
        _progress(tally, every, start)
    tally.seconds = time.perf_counter() - start
    return tally


def bench_closure(function: Callable, problems: int, seed: int, name: str, every: int = 0) -> Tally:
    """Judge ``function`` (an ``is_force_closure``) on random grasps."""
    rng = np.random.default_rng(seed)
    tally = Tally(name)
    start = time.perf_counter()
    for _ in range(problems):
        G, mu, gamma, n = closure_problem(rng)
        tally.problems += 1
        expected = clear_closure(G, mu, gamma, n)
        outcome = _call(function, (G, mu, gamma, n))
        if outcome.raised:
            tally.failures[f"raised {outcome.error}: {outcome.message[:60]}"] += 1
            continue
        verdict = as_verdict(outcome.value)
        if verdict is None:
            tally.failures["returned something else than True or False"] += 1
        elif expected is None:
            tally.notes["without a clear verdict (answered)"] += 1
        elif verdict != expected:
            tally.failures["contradicted a clear verdict"] += 1
        else:
            tally.notes[f"clearly {'in' if expected else 'not in'} force closure"] += 1
        _progress(tally, every, start)
    tally.seconds = time.perf_counter() - start
    return tally


def _default_solver_answers() -> dict:
    source = solution_answers(nbformat.read(SOLUTION, as_version=4))
    model = source["min_norm_contact_forces"]
    if ", solver=cp.CLARABEL" not in model:
        raise RuntimeError("the solution no longer names Clarabel; update --compare-default")
    return {"min_norm_contact_forces": model.replace(", solver=cp.CLARABEL", "")}


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print one line per run; non-zero exit on any failure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=10_000, help="problems of each kind")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random problems")
    parser.add_argument(
        "--compare-default",
        action="store_true",
        help="also run the contact-force model with cvxpy's default solver (not counted)",
    )
    parser.add_argument(
        "--progress", type=int, default=0, help="print the counts so far every N problems"
    )
    parser.add_argument(
        "--only", choices=["forces", "closure"], help="run one of the two benchmarks only"
    )
    args = parser.parse_args(argv)
    model = answer_namespace(SOLUTION)
    tallies = []
    if args.only in (None, "forces"):
        name = "min_norm_contact_forces (solution, Clarabel) and the reference"
        function = model["min_norm_contact_forces"]
        tallies.append(bench_forces(function, args.problems, args.seed, name, args.progress))
        print(tallies[-1].line(), flush=True)
    if args.only in (None, "closure"):
        name = "is_force_closure (solution, HiGHS) against the reference's clear verdicts"
        function = model["is_force_closure"]
        tallies.append(bench_closure(function, args.problems, args.seed + 1, name, args.progress))
        print(tallies[-1].line(), flush=True)
    if args.compare_default and args.only in (None, "forces"):
        default = answer_namespace(SOLUTION, _default_solver_answers())
        name = "for comparison: min_norm_contact_forces with cvxpy's default solver"
        tally = bench_forces(default["min_norm_contact_forces"], args.problems, args.seed, name)
        print(tally.line())
    return 1 if any(tally.failures for tally in tallies) else 0


if __name__ == "__main__":
    sys.exit(main())
