"""What the operator asks, validated (SPEC sections 1, 5, 8, 11).

In: parameter values (polygon, holes, camera, fleet size, coverage length or GSD, limits).
Out: ``MissionGeometry`` (``geometry``) — the area and its holes (``polygon``, ``holes``), the
``Camera`` and the physical ``Envelope`` — and the uniform line's camera centres. Every later
stage takes these as given. ``energy`` is a UAV's power and the energy of a flight (SPEC
section 12).
"""
