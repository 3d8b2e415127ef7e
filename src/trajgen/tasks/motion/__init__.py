"""The paper's motion-shape and tool-use tasks: wiping, shaking, stirring, drawing."""
