"""Embedding: the FMU export."""
