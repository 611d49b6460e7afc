"""Exports the field reads: LeRobot v3.0 datasets and robomimic HDF5 files.

``resample`` (fixed-fps resampling, pure numpy/scipy) → ``episodes`` (collecting episodes from
demonstration files, directories, sessions, a skill or a plan) → ``lerobot`` / ``robomimic``
(the writers; pyarrow and h5py, the optional extra ``pip install 'arc-editor[export]'``, are
imported only when a writer runs).
"""

from arc_editor.export.episodes import Episode, ExportError, collect
from arc_editor.export.resample import Resampled, resample

__all__ = ["Episode", "ExportError", "Resampled", "collect", "resample"]
