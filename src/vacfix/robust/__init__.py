"""Plans that survive what is not known exactly: worst-case verdicts over an uncertainty set.

* :mod:`vacfix.robust.uncertainty`: the set (:class:`UncertaintySet`), its defaults, files.
* :mod:`vacfix.robust.cases`: the set as load cases (vertices) and judge parameters.
* :mod:`vacfix.robust.worst`: nominal and worst-case verdict per screw of one configuration, and its driver.
* :mod:`vacfix.robust.polygon`: how far the COM may move before some screw fails (top view).
* :mod:`vacfix.robust.search`: ``--robust``, the exact search by the worst-case key.
* :mod:`vacfix.robust.choose`: the robust plan's n and what to say about the nominal one.
* :mod:`vacfix.robust.figures`: the top view with the COM region and polygons, nominal vs worst-case bars.
* :mod:`vacfix.robust.plan`: a whole plan over the set: :func:`assess_plan` (is the nominal plan robust; every
  ``vacfix plan``) and :func:`plan_robust` (``vacfix plan --robust``), both giving a :class:`Robustness` (plan.json's
  ``robustness`` section).

The MuJoCo Monte-Carlo check is :func:`vacfix.sim.monte_carlo`.
"""

from vacfix.robust.cases import VertexLoads, robust_loads, robust_params, vertex_loads
from vacfix.robust.choose import RobustChoice, choose_robust
from vacfix.robust.plan import Robustness, assess_plan, plan_robust
from vacfix.robust.polygon import ComPolygon, com_polygon
from vacfix.robust.search import RobustSearch, robust_judge, search_robust
from vacfix.robust.uncertainty import (
    GROUPS,
    UncertaintySet,
    load_uncertainty,
    nominal_set,
    uncertainty_from_dict,
)
from vacfix.robust.worst import (
    RobustAssessment,
    RobustScrew,
    assess_robust,
    assess_robust_params,
    placements,
    shift_contacts,
)

__all__ = [
    "GROUPS",
    "ComPolygon",
    "RobustAssessment",
    "RobustChoice",
    "RobustScrew",
    "RobustSearch",
    "Robustness",
    "UncertaintySet",
    "VertexLoads",
    "assess_plan",
    "assess_robust",
    "assess_robust_params",
    "choose_robust",
    "com_polygon",
    "load_uncertainty",
    "nominal_set",
    "placements",
    "plan_robust",
    "robust_judge",
    "robust_loads",
    "robust_params",
    "search_robust",
    "shift_contacts",
    "uncertainty_from_dict",
    "vertex_loads",
]
