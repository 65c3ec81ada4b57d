"""ovnav: a MuJoCo sim-to-real platform for open-vocabulary object-goal navigation on an iRobot Create 3.

The import package lives under the ``platform/`` source root; there is deliberately no
``platform/__init__.py`` so that the standard library's ``platform`` module is never shadowed.
"""

__version__ = "0.1.0"
