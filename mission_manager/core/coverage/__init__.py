"""Coverage path planning (SPEC sections 2 and 11, paper IV.B).

In: ``MissionGeometry`` (area, holes, L, the line's cameras) and a sweep direction.
Out: ``CoveragePlan`` — lanes (``lanes.Lane``), the ordered waypoints and their headings — built
by the boustrophedon of ``lanes`` or, with holes, by the cell decomposition of ``cells`` over
``line_region`` (what one line can fly in one frame), ``directions`` (each cell's own axis and
the turning points), ``route`` (transits round the no-fly zones) and ``order`` (the cells'
order).
"""
