"""The browser layer: a plain scene-state model, its viser renderer and the GUI."""
