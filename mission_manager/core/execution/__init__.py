"""Flying the plan (SPEC sections 8 and 9).

In: a ``FlightPlan`` (``reference``: the trajectory with its geometry and id), operator
commands, the fleet's poses (``health``).
Out: the supervisor's ``Snapshot`` (``snapshot``) — phase, mission clock tau (``clock``), mode,
inspection, join, fleet health — from which every setpoint is a pure function of time
(``reference.formation_at``); ``persistence`` writes and reads it for restarts.
"""
