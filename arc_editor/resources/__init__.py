"""The files shipped with the package: ``scenes/`` and ``constraints/``.

In a source checkout they stay at the top of the repository and this package is empty; a wheel
carries them here as ``arc_editor/resources/scenes`` and ``arc_editor/resources/constraints``
(``setup.py`` maps the two directories). Look them up with :mod:`arc_editor.paths`, never here.
"""
