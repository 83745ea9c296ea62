"""The model's runtime: the compiled library, parameters, inputs, the simulation and its outputs."""
