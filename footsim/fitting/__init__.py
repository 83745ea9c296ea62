"""Identification: fitting the model's force to recordings, with intervals."""
