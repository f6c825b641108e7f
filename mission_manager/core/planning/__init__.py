"""The offline pipeline and its configuration (SPEC sections 7, 9, 11).

In: parameter values (the YAML every node reads).
Out: ``MissionConfig`` (``config``), the area's coverage choice (``area``: sweep direction, start,
cells), the whole ``MissionPlan`` (``plan``: coverage -> trajectory -> formation, what
``mission-plan`` writes), re-fly plans over coverage gaps (``refly``) and the split of the
mission time axis into battery-sized sorties (``sorties``).
"""
