"""Linearised analysis of the assembled loops: operating points, named linear models, loop
gains opened at a named signal, margins, modes and root loci (thesis Ch. 3-4, 6).

Operating points
    :func:`operating_point` starts ``control.find_operating_point`` from the assembly's
    analytic equilibrium (``asm.equilibrium``; a crude guess lands on a wrong branch:
    docs/model.md, Linear analysis) and checks the branch it found
    (:func:`check_turbine_branch`: partial load, speed limit, full load).  *Neutral modes*
    -- directions along which the model has a continuum of equilibria, seen as zero
    eigenvalues -- are detected from the null space of the Jacobian and handled by holding
    one state per mode at its conventional value (the variable set point ``pset_P_set`` =
    P_g, Sec. 4.2.1; the pitch integral ``pitch_x_int`` = 0 when the pitch integral does not
    leak, t_leak = 0) and dropping one dependent equation (``find_operating_point``'s
    ``ix``/``idx``).  They are reported, never hidden: :attr:`OperatingPoint.neutral` names
    them and :func:`modes` flags their eigenvalues.

Linear models
    :func:`linearize` linearises the fused ``nlsys`` (``asm.fused_nlsys``, same names as
    ``asm.ios``, about ten times cheaper) with ``copy_names=True``.  python-control's
    ``linearize`` uses forward differences; where a state sits exactly on a limit (the pitch
    at beta_min with beta0 = 0) the two one-sided Jacobians differ -- :attr:`OperatingPoint.kinks`
    lists those states and ``sides={"pitch_beta_f": -1}`` takes the other side.

Loops (why this way)
    A loop is opened at a named signal: :func:`open_loop` linearises every block at its own
    operating values (the block's inputs gathered from the fused output evaluation), gives
    the chosen consumers of the signal a fresh input name in those *linear copies* and
    reconnects them by name with ``control.interconnect``.  The nonlinear blocks and the
    assemblies stay untouched (no break blocks in the thesis diagrams), any signal -- a
    state output or a static one such as the regulator's output -- can be opened, and a
    consumer-specific break (the frequency into the regulator but not into the hydro
    governors) is one argument.  Closing the broken loop again reproduces the fused
    linearisation's eigenvalues (a test).  Sign convention: negative feedback,
    ``L = -(signal produced)/(signal consumed)``, S = 1/(1 + L), T = L/(1 + L).

Margins
    From the frequency response on a dense logarithmic grid, crossings bracketed on the
    grid and refined on the exact response (:func:`margins`); python-control's
    ``stability_margins`` goes through transfer-function polynomials and is wrong on
    systems of 30+ states (docs/model.md, Linear analysis), so it is only a cross-check (:func:`ct_margins`).

Modes and root loci
    Eigenvalues of the closed state-space matrix with damping, frequency and participation
    factors from right and left eigenvectors (:func:`modes`); root loci by re-linearising at
    each gain (the equilibrium may move with the gain) and taking ``eig(A(k))``
    (:func:`gain_locus`).

The package's modules (every public name is also imported here): ``operating`` (operating
points, neutral modes, the branch check), ``linearisation`` (the linear model, the blocks
linearised one by one, loops opened at a signal), ``response`` (frequency response and
margins), ``modal`` (modes and root loci), ``compare`` (the linear model against the
nonlinear one) and ``point`` (everything at one operating point).
"""

from __future__ import annotations

from .compare import (
    StepComparison,
    step_compare,
)
from .linearisation import (
    Loop,
    closed_loop,
    linear_blocks,
    linearize,
    open_loop,
    standard_loops,
)
from .modal import (
    Mode,
    gain_locus,
    modes,
    worst_damping,
)
from .operating import (
    NEUTRAL_CONVENTIONS,
    NEUTRAL_TOL,
    OperatingPoint,
    OperatingPointError,
    check_turbine_branch,
    jacobian_sides,
    operating_point,
)
from .point import (
    PointAnalysis,
    analyse_point,
)
from .response import (
    Margins,
    ct_margins,
    default_grid,
    freqresp,
    margins,
    phase_margin,
)

__all__ = [
    "NEUTRAL_TOL",
    "NEUTRAL_CONVENTIONS",
    "OperatingPointError",
    "OperatingPoint",
    "operating_point",
    "check_turbine_branch",
    "linearize",
    "jacobian_sides",
    "linear_blocks",
    "closed_loop",
    "Loop",
    "open_loop",
    "standard_loops",
    "freqresp",
    "Margins",
    "margins",
    "phase_margin",
    "ct_margins",
    "Mode",
    "modes",
    "worst_damping",
    "gain_locus",
    "default_grid",
    "StepComparison",
    "step_compare",
    "PointAnalysis",
    "analyse_point",
]
