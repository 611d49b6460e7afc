"""CC-LfD: learn keyframe skills from constraint-annotated demonstrations (thesis ch. 2).

Pipeline: :mod:`.alignment` (DTW) → :mod:`.keyframes` (segmentation) → :mod:`.keyframe_model`
(KDE, relearning, culling) → :mod:`.reconstruction` (Alg. 3). :mod:`.skill` ties them together
and supports incremental edits; :mod:`.skill_file` saves and loads skills without pickle.
"""

from arc_editor.lfd.joint_path import JointPath
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.lfd.reconstruction import Reconstruction, Waypoint
from arc_editor.lfd.skill import DemoReference, Skill, build_skill
from arc_editor.lfd.skill_file import SkillFileError, load_skill, save_skill

__all__ = [
    "DemoReference",
    "JointPath",
    "LearningParameters",
    "Reconstruction",
    "Skill",
    "SkillFileError",
    "Waypoint",
    "build_skill",
    "load_skill",
    "save_skill",
]
