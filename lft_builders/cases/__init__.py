"""Embedded example cases: the registry (``load_case``) and the models behind it."""
