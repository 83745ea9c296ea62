"""Force-plate recordings and stance inputs: the readers (CSV, .mot, C3D), stance detection, the other foot."""
