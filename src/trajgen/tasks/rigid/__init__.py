"""The paper's 18 tasks on rigid objects, one module each."""
