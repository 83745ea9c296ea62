"""Design studies: parameter surveys with sensitivity indices, and sole optimisation."""
