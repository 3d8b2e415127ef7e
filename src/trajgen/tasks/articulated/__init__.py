"""The articulated, insertion and cloth tasks of the paper's second suite (one module each)."""
