"""trajgen: language models as zero-shot trajectory generators.

A language model, given one task-agnostic prompt and an object detector, writes
code that outputs dense end-effector pose sequences; a robot follows them; the
model judges from tracked object motion whether it succeeded and re-plans if not.
"""

__version__ = "0.1.0"
