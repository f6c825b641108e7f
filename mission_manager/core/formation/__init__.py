"""The line formation (SPEC sections 4, 5, 8, 9; paper IV.A, IV.D).

In: the leader reference (``progress``: where the leader is at mission time tau) and the
geometry.
Out: every agent's offsets and altitudes (``law``: eqs. 8-13, layouts for surveillance and
inspection), tiling transitions between layouts (``transition``), inspection areas from a
request (``inspection``) and the joins that lead the UAVs to their slots (``join``).
"""
