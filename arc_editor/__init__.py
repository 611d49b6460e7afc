"""ARC Editor: teach a Rethink Sawyer a skill from demonstrations and shape it with constraints."""

__version__ = "0.1.0"
