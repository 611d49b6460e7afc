"""Sub-commands of the ``arc-editor`` CLI (see :mod:`arc_editor.cli`)."""
