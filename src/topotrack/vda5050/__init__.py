"""VDA 5050, the AGV–fleet-manager interface: its messages declared for releases 2.0 and 2.1
(:mod:`.messages`), the protocol's rules beyond the schemas (:mod:`.rules`), orders made from planned
routes (:mod:`.orders`) and a linter (:mod:`.lint`) — ``topotrack vda5050 order`` and ``lint``."""

from .lint import Finding, lint
from .messages import MESSAGES, VERSIONS, message_spec
from .orders import route_order

__all__ = ["Finding", "lint", "MESSAGES", "VERSIONS", "message_spec", "route_order"]
