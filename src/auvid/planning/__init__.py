"""3D route planning: voxel sea models (synthetic trench, S-57 ENC, gridded bathymetry), an exact
conservative line of sight, and 3D A*, Theta* and Lazy Theta* on the 26-neighbour grid."""

from auvid.planning.sea import Margins, SeaModel, from_seabed, synthetic_trench
from auvid.planning.search import PLANNERS, GridPlanner, NoRouteError, PlanResult, plan

__all__ = ["PLANNERS", "GridPlanner", "Margins", "NoRouteError", "PlanResult", "SeaModel",
           "from_seabed", "plan", "synthetic_trench"]
