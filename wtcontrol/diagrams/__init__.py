"""The thesis's block diagrams, drawn from the blocks and assembled systems themselves.

The thesis's figures are missing from its text; these pictures are generated from the model so
that they cannot drift from it:

* **System diagrams** (Figs. 3.1, 6.1, 7.1) come from an :class:`~wtcontrol.models.turbine.Assembly`:
  one box per block (name, states, parameter count), one arrow per connection resolved by
  signal name and labelled ``name [unit]`` (:func:`wtcontrol.core.signals.unit`), the external
  inputs on the left, the exposed outputs on the right.  Layout: longest-path layers from the
  inputs after the feedback edges are removed (depth-first from the inputs, or named
  feedback signals); feedback edges are routed below the boxes, long forward edges above.
* **Block diagrams** of the controller figures (Figs. 3.3, 3.6, 4.1-4.5, 4.7, 4.8) draw the
  internal chain of each block (curve, PI, x omega, low-pass, limiter ...) from a small
  declarative description in :mod:`wtcontrol.diagrams.figures`.  The interface -- input and
  output signals with units, states, parameter names with values, units and sources -- is
  generated from the :class:`~wtcontrol.models.blocks.BlockSpec` and the
  :class:`~wtcontrol.core.params.ParamSet` dataclasses; the description is checked against them
  (:func:`check_block_figure`): every element's parameters and states must exist in its
  block, every input, output, state and parameter of the block must appear (or be declared
  as shown elsewhere), so a renamed signal or parameter fails loudly instead of leaving a
  stale picture.

:func:`signature` gives, for each figure, what its picture shows (signals, connections,
parameter names, units) as plain data; :func:`write_all` writes every picture, their
signatures (``signatures.json``) and an index (``README.md``) atomically.
``tests/test_diagrams.py`` compares the committed ``diagrams/signatures.json`` with the code.

Pure matplotlib (``matplotlib.figure.Figure``, no pyplot state, Agg-safe); no graphviz.

Modules: :mod:`.figures` (the thesis figures, described declaratively -- the only file to
open to change a figure), :mod:`.model` (the description's vocabulary), :mod:`.check` (drift
check and signatures), :mod:`.blockdraw` (rendering of controller figures), :mod:`.layout`
(layout engine and router of system figures), :mod:`.canvas` (drawing primitives),
:mod:`.output` (draw, signature, write_all).
"""

from __future__ import annotations

from .blockdraw import block_overlaps, draw_block_figure
from .canvas import DPI
from .check import check_block_figure
from .figures import FIGURES, FigureInfo, block_figure, figure_ids
from .figures import _norm_id as _norm_id  # figure-id parsing, used by the tests
from .figures import _optional as _optional  # optional builder lookup, used by the tests
from .layout import assembly_diagram, assembly_signature
from .model import BlockFigure, DiagramError, Element, FigureUnavailable, Wire
from .output import available_figures, draw, signature, signatures, write_all

__all__ = [
    "DPI",
    "DiagramError",
    "FigureUnavailable",
    "FigureInfo",
    "Element",
    "Wire",
    "BlockFigure",
    "FIGURES",
    "figure_ids",
    "available_figures",
    "block_figure",
    "check_block_figure",
    "block_overlaps",
    "draw",
    "draw_block_figure",
    "assembly_diagram",
    "assembly_signature",
    "signature",
    "signatures",
    "write_all",
]
