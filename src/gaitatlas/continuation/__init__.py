"""Generic numerical continuation of solution curves of F: R^m -> R^(m-1).

Problem, algorithm and options are separate (as in BifurcationKit.jl)::

    from gaitatlas.continuation import ContinuationProblem, ContinuationOptions, Palc, continuation, switch_branch

    prob = ContinuationProblem(lambda u: [u[1] * u[0] - u[0] ** 3], [0.0, -1.0], monitors={"lambda": 1})
    branch = continuation(prob, Palc(), ContinuationOptions(limits={"lambda": (-1.0, 1.0)}))
    bp = branch.special("branch_point")[0]
    seed_up, seed_down = switch_branch(prob, branch, bp)
    other = continuation(prob, Palc(), ContinuationOptions(limits={"lambda": (-1.0, 1.0)}), start=seed_up)

Two-parameter continuation of folds, branch points and period doublings:
`ParameterFamily`, `follow_codim2`, `follow_special_point`, `write_critical`
(module `codim2`).

See docs/continuation.md.
"""

from .branch import Branch, Seed, SpecialPoint, StopReason
from .codim2 import (
    Codim2Curve,
    Codim2Problem,
    ParameterFamily,
    follow_codim2,
    follow_special_point,
    read_critical,
    write_critical,
)
from .corrector import NewtonFailure, bordered_determinant, newton_correct, null_space, unit_tangent
from .driver import continuation
from .options import ContinuationOptions
from .palc import Palc
from .problem import (
    FD_STEP,
    ContinuationError,
    ContinuationProblem,
    ContinuationStop,
    EvaluationFailure,
    TestFunction,
    component_name,
    fd_jacobian,
    period_doubling_test,
)
from .redundant import RedundantSystem
from .switching import (FD2_STEP, BranchSwitchError, bifurcation_directions, isotropy_directions,
                        second_derivative, switch_branch)

__all__ = [
    "write_critical",
    "read_critical",
    "follow_special_point",
    "follow_codim2",
    "ParameterFamily",
    "Codim2Problem",
    "Codim2Curve",
    "Branch",
    "BranchSwitchError",
    "ContinuationError",
    "ContinuationOptions",
    "ContinuationProblem",
    "ContinuationStop",
    "EvaluationFailure",
    "FD2_STEP",
    "FD_STEP",
    "NewtonFailure",
    "Palc",
    "RedundantSystem",
    "Seed",
    "SpecialPoint",
    "StopReason",
    "TestFunction",
    "bifurcation_directions",
    "isotropy_directions",
    "bordered_determinant",
    "component_name",
    "continuation",
    "fd_jacobian",
    "period_doubling_test",
    "newton_correct",
    "null_space",
    "second_derivative",
    "switch_branch",
    "unit_tangent",
]
