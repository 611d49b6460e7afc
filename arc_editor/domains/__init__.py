"""Task domains built on the generic planners: each brings its own constraints, planning space
and demonstration loading. The core (:mod:`arc_editor.planning` and below) never imports them."""
