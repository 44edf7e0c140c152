"""The conservation equations of the pair passes: mass (``continuity``, or ``summation`` density), momentum and
energy (``momentum_energy``), and the velocity gradient the stress rate reads (``velocity_gradient``)
(docs/physics.md §3, §4). Each module's ``pair`` hook is written once for both pair passes: the gather pass
(every neighbour of i, ``ctx.symmetric`` False) and the symmetric pass (each pair once, the neighbour's share
scattered to j).
"""
