"""Vector constraints on a whole run's ε-TIN (issue 22): breaklines, flat areas and a boundary.

Modules: :mod:`.lines` (the user's constraints as one planar straight-line graph on the lattice),
:mod:`.triangulation` (a mutable constrained lattice triangulation grown from a TIN) and
:mod:`.conform` (the conforming stage, :func:`.conform.conform_tin`).
"""
