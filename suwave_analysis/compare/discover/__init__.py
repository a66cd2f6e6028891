"""Discovery of a missing term that no catalogue effect explains.

* ``terms``: sparse regression of the residual on a library of candidate terms (STLSQ, stability selection).
* ``direct``: impact and thrust, whose measured channel is itself a force.
* ``takeoff``: takeoff, through a sensitivity library of generalised-force terms.
"""
