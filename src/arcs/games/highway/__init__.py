"""The highway scenarios (highway-env): merge from an on-ramp, exit, cut-in from an on-ramp.

Each scenario is a subclass of a highway-env env with two controlled cars
(car 0 the victim, car 1 the attacker), wrapped in the project's two-player
game protocol (:class:`arcs.games.highway.game.HighwayGame`).  Victims:
``rule:idm`` (IDM/MOBIL inside the simulator) and ``builtin:highway-*-dqn``
(Q-networks trained by ``scripts/train_highway_victims.py``), both in :mod:`arcs.victims`.
"""
