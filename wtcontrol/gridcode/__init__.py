"""Does this wind farm qualify?  Nordic FCR-N / FCR-D / FFR prequalification and the RfG
frequency tests, simulated on the thesis's farm model and on its linearisation.

The farm (or one datasheet turbine) runs alone on a stiff bus with the test frequency as
the frequency its regulator measures (:mod:`~wtcontrol.gridcode.farm`); the tests are
built from the test programme's rates, targets and holds (:mod:`~.signals`); every
requirement is judged with its value, limit and source (:mod:`~.evaluate`); the numbers
of each edition carry their document, version and section (:mod:`~.editions`); the
capacity a product can be sold for, bounded by the headroom, and its energy cost are
:mod:`~.capacity`'s; :mod:`~.report` writes gridcode.md/html, figures, summary.json and
the time series.

>>> from wtcontrol import gridcode as gc
>>> farm = gc.Farm(regulator="f-reg", beta0=3.3, wind=12.0)     # doctest: +SKIP
>>> q = gc.qualify(farm, "fcr-d-up")                             # doctest: +SKIP
>>> print(q.table())                                             # doctest: +SKIP

``wtcontrol gridcode --product fcr-d-up --out DIR`` is the same from the command line.
"""

from .capacity import answer_capacity, capacity_table, largest_capacity, least_deloading
from .editions import (
    FCR_PRODUCTS,
    PRODUCTS,
    RFG_PRODUCTS,
    FcrEdition,
    FfrEdition,
    GridcodeError,
    RfgParams,
    grid_models,
    product,
)
from .farm import Farm
from .qualify import Qualification, capacity_bound, qualify

__all__ = ["Farm", "qualify", "Qualification", "capacity_bound", "largest_capacity",
           "least_deloading", "capacity_table", "FcrEdition", "FfrEdition", "RfgParams",
           "GridcodeError", "PRODUCTS", "FCR_PRODUCTS", "RFG_PRODUCTS", "product",
           "grid_models", "answer_capacity"]
