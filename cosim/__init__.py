"""Python side of the quadruped CPG project: Exudyn model (``cosim.model``) and co-simulation tools."""
