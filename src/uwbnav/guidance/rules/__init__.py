"""The guide's rules, one concern per module, over one shared :class:`~.context.GuideContext`.

:class:`uwbnav.guidance.guide.Guide` is the public face: it takes fixes, headings, ticks and
routes, keeps the trip's health and progress, and hands the decision of what to say to the
handler of the trip's current state. A maintainer changes one rule in one place:

=====================  ===================================================================
module                 the rule
=====================  ===================================================================
``context``            what the rules share: the person, the speaker, the map probe, the trip
``health``             position or direction lost, and back
``progress``           progress along the route, arrival, silent re-routing, goal callouts
``pacing``             how long and how far things take for this person (stop, walk off)
``ways``               which way to send someone: pursuit, the far way, a bearing kept clear
``corners``            where the route really turns, and when its turn must be said
``lookahead``          the clear walk ahead and when it is a danger ("Stop.")
``prompts``            saying a turn, a send-off, a nudge or "Stop." and what each expects
``notices``            information said only where it cannot hold up a direction cue
``chime_learning``     learning the person's simple delay and turning rate from the chime
``orient``             ORIENT: a standing user is sent off or told how to face the way
``turn``               TURN: a turn being carried out, ended by the chime
``walk``               WALK: quiet unless a corner, a drift or something ahead
``halt``               HALT: after "Stop.", a new route from where they stand
=====================  ===================================================================

Every threshold is a field of :class:`~uwbnav.guidance.params.GuidanceParams` with its reason.
"""
