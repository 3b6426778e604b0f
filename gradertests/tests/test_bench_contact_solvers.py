"""The solver benchmark of 05 on a few problems: it runs, and it counts wrong answers."""

import numpy as np

from gradertests.bench.contact_solvers import bench_closure, bench_forces, main


def test_the_model_answers_pass_a_short_run(capsys):
    assert main(["--problems", "4"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2
    assert [line.split(" ")[0] for line in lines] == ["min_norm_contact_forces", "is_force_closure"]
    assert all(", 0 failures" in line for line in lines)


def test_wrong_answers_are_counted_as_failures():
    def pinv(G, w, mu, gamma, n):
        return np.linalg.pinv(G) @ (-w)

    forces = bench_forces(pinv, 6, seed=0, name="pinv")
    assert forces.problems == 6 and sum(forces.failures.values()) > 0

    def always(G, mu, gamma, n):
        return True

    closure = bench_closure(always, 12, seed=1, name="always")
    assert closure.failures["contradicted a clear verdict"] > 0  # every clear "no"
    assert closure.notes["clearly not in force closure"] == 0
