"""The ``vsensor`` command line and its reports : the surface a cell integrator touches first.

It composes :mod:`vsensor`, :mod:`robots` and :mod:`planner`; nothing of the project imports it.
"""
