"""Reproductions of the thesis's tables and figures, measured on this project.

:mod:`.repair` (Table 2.2, with its task :mod:`.oracle`), :mod:`.ipd` (Tables 4.2/4.3),
:mod:`.sampling` (Domain I, Fig. 4.12), :mod:`.plots` (their figures; matplotlib is the optional
``plots`` extra) and :mod:`.thesis` (the published figures printed beside ours). The CLI's
``arc-editor bench`` and the scripts in ``benchmarks/`` call these and choose where results go;
the core (robot, constraints, demos, lfd, planning, teleop, scene) never imports this package.
"""
