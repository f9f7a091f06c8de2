"""Voice guidance: deviation → command, arrival, callouts, off-route, position loss, buttons.

Pure computation: no driver, no config loader, no daemon, no clock (times come in as ``t``).
See docs/guidance.md for the rules and the reason behind every default.
"""

from uwbnav.guidance.actions import CancelNavigation, RepeatLast, ReplanRequest, StartNavigation, WhereAmI
from uwbnav.guidance.catalog import Catalog, CatalogError, Language, format_number
from uwbnav.guidance.deviation import COMMANDS, classify, direction_of
from uwbnav.guidance.guide import GUIDE_KEYS, PRIORITIES, Guide, Out, spoken_distance_m
from uwbnav.guidance.params import GuidanceParams
from uwbnav.guidance.route_geometry import RouteGeometry, project_to_segment
from uwbnav.guidance.selector import SELECTOR_KEYS, Action, Selector, spoken_name

__all__ = [
    "COMMANDS",
    "GUIDE_KEYS",
    "PRIORITIES",
    "SELECTOR_KEYS",
    "Action",
    "CancelNavigation",
    "Catalog",
    "CatalogError",
    "GuidanceParams",
    "Guide",
    "Language",
    "Out",
    "RepeatLast",
    "ReplanRequest",
    "RouteGeometry",
    "Selector",
    "StartNavigation",
    "WhereAmI",
    "classify",
    "direction_of",
    "format_number",
    "project_to_segment",
    "spoken_distance_m",
    "spoken_name",
]
