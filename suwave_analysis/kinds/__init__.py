"""Trial kinds: everything decided once per kind of trial (thrust step, drop, takeoff).

* ``base``: :class:`~.base.Measurement` (a trial seen through its sensor), phases and event records.
* ``thrust``, ``impact``, ``takeoff``: one module per kind.
* ``trials``: loading trials of one kind from paths or records.
"""
