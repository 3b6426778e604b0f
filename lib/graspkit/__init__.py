"""graspkit: the student library of a course on convex optimization and grasp analysis.

The package holds the basics the notebooks build on (spatial algebra, shapes and
contact frames), plotting helpers that draw the student's own results, seeded
problem generators, property checks for visible tests and a cvxpy status helper.
It holds no graded answer: those live in the assignments' solution regions.

Heavy dependencies (cvxpy, matplotlib, sympy) are imported by the submodules that
need them, so ``import graspkit`` stays fast.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
