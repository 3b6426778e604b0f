"""06_grasp_quality's walkthrough backs its claims: run it once and read what it computed.

The notebook prints its cross-checks (the classic planar verdicts, the two epsilon
methods, the L-infinity bounds, the antipodal theorem, the centre of mass by hand, the
gravity bound); this test runs the solution in a fresh kernel and holds each printed
result to what the prose says.
"""

from __future__ import annotations

import os
import re

import nbformat
import pytest
from nbclient import NotebookClient

from gradertests.course.layout import REPO_ROOT, notebook_path, present_assignments

ASSIGNMENT = "06_grasp_quality"

pytestmark = [
    pytest.mark.xdist_group(ASSIGNMENT),
    pytest.mark.skipif(ASSIGNMENT not in present_assignments(), reason="06 is not listed"),
]


@pytest.fixture(scope="module")
def printed() -> str:
    path = notebook_path(REPO_ROOT / "solutions", ASSIGNMENT)
    notebook = nbformat.read(path, 4)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), env.get("PYTHONPATH")]))
    client = NotebookClient(
        notebook,
        timeout=300,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute(env=env)
    return "\n".join(
        output.get("text", "")
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
        if output.output_type == "stream"
    )


def test_the_classic_planar_grasps_get_their_known_verdicts(printed):
    lines = [line for line in printed.splitlines() if "known:" in line]
    assert len(lines) == 9
    assert all(line.endswith("agrees") for line in lines), lines


def test_closure_of_the_offset_fingers_starts_just_above_mu_025(printed):
    first = float(re.search(r"offset fingers\s+first closing mu on the grid: ([\d.]+)", printed)[1])
    assert 0.25 < first <= 0.27


def test_the_two_epsilon_methods_agree_to_1e_9(printed):
    differences = re.findall(r"largest difference between the two methods.*?: ([\d.e+-]+)", printed)
    assert len(differences) == 2, "random wrench sets and the pear's grasps"
    assert all(float(d) <= 1e-9 for d in differences), differences
    closing = re.search(r"grasps of the pear \((\d+) of them force closure\)", printed)
    assert 0 < int(closing[1]) < 12, "the pear's cross-check covers closing and non-closing grasps"


def test_l_infinity_lies_between_epsilon_and_k_epsilon(printed):
    assert printed.count("between eps and k eps: True") == 3


def test_every_sampled_antipodal_pair_closes_the_grasp(printed):
    assert "all 40 force closure: True" in printed


def test_the_centre_of_mass_and_the_gravity_bound_check_out(printed):
    assert float(re.search(r"difference: ([\d.e+-]+) m", printed)[1]) <= 1e-12
    assert "respected: True" in printed
